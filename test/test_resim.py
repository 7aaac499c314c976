"""refuel resim: a log re-simulated from its stored scenario and inputs reproduces itself."""
import math

import pytest

from refuel_ros.cli import main
from refuel_ros.errors import RefuelError
from refuel_ros.log import BagWriter
from refuel_ros.resim import resimulate


def test_offline_log_resimulates_with_zero_deviation(tmp_path, capsys):
    out = tmp_path / 'run'
    assert main(['simulate', 'trmm_55', '--duration', '300', '--rate', '0.5', '--out',
                 str(out)]) == 0
    deviations, what = resimulate(out)
    assert 'refuel simulate' in what
    assert {d.topic for d in deviations} >= {'refuel/attitude', 'refuel/torque/drag', '/clock'}
    assert all(d.max_abs == 0.0 and d.unmatched == 0 and d.compared == 151 for d in deviations)
    assert main(['resim', str(out)]) == 0
    assert 'largest deviation 0.000e+00' in capsys.readouterr().out


def test_log_without_scenario_is_refused(tmp_path):
    with BagWriter(tmp_path / 'bare') as bag:
        bag.add_topic('/x', 'std_msgs/msg/Float64')
    with pytest.raises(RefuelError, match='no refuel_ros scenario record'):
        resimulate(tmp_path / 'bare')


def test_node_logs_resimulate_exactly(ros_context, tmp_path):
    """Lockstep with a scripted controller, and free running with flow and torque commands."""
    pytest.importorskip('rclpy')
    from geometry_msgs.msg import Vector3Stamped
    from std_msgs.msg import Float64

    from ros_harness import Harness

    for lockstep in (True, False):
        log = tmp_path / f'node_{lockstep}'
        h = Harness(ros_context, real_time_factor=0.0, lockstep=lockstep, record=str(log),
                    control_timeout_s=0.05)
        try:
            torque = h.publisher(Vector3Stamped, 'refuel/control_torque')
            flow = h.publisher(Float64, 'refuel/flow_rate_cmd')

            def command_flow(n):
                if n % 20 == 0:
                    flow.publish(Float64(data=0.002 * n % 0.05))
            answer = h.answering(torque, lambda ns: (0.0, 0.01 * math.cos(ns / 1e8), 0.0),
                                 command_flow)
            h.spin_until(lambda: answer() or h.node.steps >= 120)
        finally:
            h.close()
        deviations, what = resimulate(log)
        assert 'sim_node' in what
        assert all(d.unmatched == 0 for d in deviations), deviations
        assert max(d.max_abs for d in deviations) == 0.0, deviations
        assert min(d.compared for d in deviations) >= 120


def test_resim_memory_does_not_grow_with_the_log(tmp_path):
    """Issue 22: resim held every recorded and rebuilt message (a 3-minute flat-out log took
    721 MB). It walks the log and the re-run side by side now: ten times the log, measured
    by the peak of what Python allocated (tracemalloc), not by a clock."""
    import tracemalloc
    from refuel_ros.cli import main
    from refuel_ros.resim import resimulate
    peaks = {}
    for name, duration in (('short', '10'), ('long', '100')):
        log = tmp_path / name
        assert main(['simulate', 'centaur_10', '--duration', duration, '--rate', '20',
                     '--out', str(log)]) == 0
        tracemalloc.start()
        deviations, _ = resimulate(log)
        peaks[name] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert max(d.max_abs for d in deviations) == 0.0
    # what is left grows with the re-run's own trajectory (refuel simulate's, about 3 KB a
    # sample: 2.6 -> 8.2 MB here); holding every message it was 6.0 -> 56 MB (9.4x)
    assert peaks['long'] < 4.5 * peaks['short'], peaks
