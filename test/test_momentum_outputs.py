"""refuel/angular_momentum, refuel/energy and refuel/slosh on the node, in logs and in arrays."""
import numpy as np
import pytest
import yaml

from refuel_ros.analysis.arrays import load_log
from refuel_ros.simulation import Simulator
from refuel_ros.log import write_trajectory

from test_line_momentum import SLOSH, _scenario


def _effects():
    """Torque-free, off-axis line, slosh in both tanks, a 3-axis tumble and a swinging mass."""
    return _scenario(omega=(0.01, -0.02, 0.03), slosh=SLOSH)


def test_offline_log_carries_total_momentum_energy_and_slosh(tmp_path):
    sim = Simulator(_effects())
    sim.set_state(slosh=(0.01, 0.0, 0.0, -0.02) + (0.0,) * 4)
    parts = [sim.advance(20.0, 0.5)]
    sim.set_flow_rate(-2.0)  # an impulse mid-run
    parts.append(sim.advance(20.0, 0.5).rows(1))
    from refuel_ros.dynamics.output import Trajectory
    tr = Trajectory.concatenate(parts)
    write_trajectory(tmp_path / 'log', tr, sim.scenario, events=sim.events)
    arrays = load_log(tmp_path / 'log')
    h = arrays['/refuel/angular_momentum']
    assert h.frame_id == 'eci'
    assert np.array_equal(h.t, tr.t)
    assert np.linalg.norm(h.fields['vector'] - h.fields['vector'][0], axis=1).max() <= \
        1e-9 * np.linalg.norm(h.fields['vector'][0])
    energy = arrays['/refuel/energy']
    assert energy.labels == ('kinetic_energy_j', 'rotational_energy_j',
                             'slosh_potential_energy_j')
    assert np.array_equal(energy.fields['data'][:, 0], tr.kinetic_energy)
    slosh = arrays['/refuel/slosh']
    assert slosh.labels == sim.slosh_labels
    assert np.array_equal(slosh.fields['data'], tr.slosh)
    assert np.abs(tr.slosh[:, :4]).max() > 1e-3
    from refuel_ros.analysis.plots import run_figures
    figures = {f.name: f for f in run_figures(arrays)}
    assert [len(p.series) for p in figures['slosh'].panels] == [4, 4]
    assert figures['slosh'].panels[0].series[0].label == 'donor.y.displacement_m'.rsplit(
        '.', 1)[0]
    assert 'momentum_energy' in figures


@pytest.mark.ros
def test_node_publishes_constant_total_momentum_and_labelled_slosh(harness, tmp_path):
    """sim_node, RK4 at 100 Hz, torque-free with the line and slosh: every step's
    refuel/angular_momentum within 1e-9 of the first, stamped like /clock."""
    path = tmp_path / 'effects.yaml'
    path.write_text(yaml.safe_dump(yaml.safe_load(_effects().text)))
    h = harness(scenario=str(path), real_time_factor=0.0, duration_s=1.0)
    h.wait_for_discovery()
    h.spin_until(lambda: h.node.done and len(h.received['refuel/angular_momentum']) == 101
                 and len(h.received['refuel/slosh']) == 101)
    momentum = np.array([(m.vector.x, m.vector.y, m.vector.z)
                         for m in h.received['refuel/angular_momentum']])
    assert {m.header.frame_id for m in h.received['refuel/angular_momentum']} == {'eci'}
    assert np.linalg.norm(momentum - momentum[0], axis=1).max() <= \
        1e-9 * np.linalg.norm(momentum[0])
    slosh = h.received['refuel/slosh']
    assert slosh[0].layout.dim[0].label.split(',') == list(h.node.sim.slosh_labels)
    assert len(slosh[-1].data) == 8
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec
              for m in h.received['refuel/angular_momentum']]
    assert stamps == [round(k * 1e7) for k in range(101)]


@pytest.mark.ros
def test_node_diagnostics_report_momentum_line_and_slosh(harness, tmp_path):
    path = tmp_path / 'effects.yaml'
    path.write_text(yaml.safe_dump(yaml.safe_load(_effects().text)))
    h = harness(scenario=str(path), real_time_factor=0.0, duration_s=0.2)
    h.spin_until(lambda: h.node.done)
    h.node._publish_diagnostics()
    values = {kv.key: kv.value for kv in h.node.last_status.values}
    sample = h.node.sim.sample()
    assert float(values['angular_momentum_nms']) == pytest.approx(
        np.linalg.norm(sample.angular_momentum), rel=1e-8)
    assert float(values['line_momentum_nms']) > 0.0
    assert 'slosh_peak_displacement_m' in values
