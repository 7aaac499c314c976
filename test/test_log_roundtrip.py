"""Offline logs: rosbag2 layout, read back by our reader and by rosbags, equal to the arrays."""
from pathlib import Path

import numpy as np
import pytest
import yaml

from refuel_ros.simulation import Simulator
from refuel_ros.errors import RefuelError
from refuel_ros.log import BagReader, write_trajectory
from refuel_ros.scenario import load_scenario, parse_scenario


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    scenario = load_scenario('oe_astro_nextsat')
    sim = Simulator(scenario)
    sim.set_control_torque((0.01, -0.02, 0.005))
    tr = sim.advance(60.0, 0.5)
    path = tmp_path_factory.mktemp('logs') / 'oe'
    count = write_trajectory(path, tr, scenario, integrator='DOP853')
    return scenario, tr, path, count


def test_log_is_a_rosbag2_directory_with_consistent_metadata(run):
    _, tr, path, count = run
    assert sorted(p.name for p in path.iterdir()) == ['metadata.yaml', 'oe_0.mcap']
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == count
    bag = BagReader(path)
    for entry in meta['topics_with_message_count']:
        name = entry['topic_metadata']['name']
        # /diagnostics once per sim second (0..60 s), /tf_static once, the rest every sample
        expected = {'/diagnostics': 61, '/tf_static': 1}.get(name, len(tr))
        assert entry['message_count'] == bag.counts[name] == expected
        assert entry['topic_metadata']['type_description_hash'].startswith('RIHS01_')
    assert meta['duration']['nanoseconds'] == 60_000_000_000


def test_mcap_header_schemas_and_channels_follow_ros2_profile(run):
    from mcap.reader import make_reader
    _, _, path, _ = run
    with open(path / 'oe_0.mcap', 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    for schema in summary.schemas.values():
        assert schema.encoding == 'ros2msg' and '/msg/' in schema.name
    for channel in summary.channels.values():
        assert channel.message_encoding == 'cdr'
        assert set(channel.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
    assert {c.compression for c in summary.chunk_indexes} == {'zstd'}


def test_log_reproduces_simulator_arrays(run):
    _, tr, path, _ = run
    bag = BagReader(path)
    q = np.array([[m.quaternion.w, m.quaternion.x, m.quaternion.y, m.quaternion.z]
                  for _, _, m in bag.messages(['/refuel/attitude'])])
    w = np.array([[m.vector.x, m.vector.y, m.vector.z]
                  for _, _, m in bag.messages(['/refuel/angular_velocity'])])
    inertia = [m.inertia for _, _, m in bag.messages(['/refuel/mass_properties'])]
    transfer = np.array([m.data for _, _, m in bag.messages(['/refuel/transfer'])])
    stamps = [m.header.stamp for _, _, m in bag.messages(['/refuel/attitude'])]
    clock = [m.clock for _, _, m in bag.messages(['/clock'])]
    np.testing.assert_array_equal(q, tr.quaternion)
    np.testing.assert_array_equal(w, tr.omega)
    np.testing.assert_array_equal([i.iyy for i in inertia], tr.inertia[:, 1, 1])
    np.testing.assert_array_equal([i.ixy for i in inertia], tr.inertia[:, 0, 1])
    np.testing.assert_array_equal([i.com.x for i in inertia], tr.com[:, 0])
    np.testing.assert_array_equal(transfer[:, 3], tr.transferred)
    np.testing.assert_array_equal(transfer[:, 2], tr.flow_rate)
    assert [(s.sec, s.nanosec) for s in stamps] == [(c.sec, c.nanosec) for c in clock]
    torque = np.array([[m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z]
                       for _, _, m in bag.messages(['/refuel/torque/mass_flow'])])
    np.testing.assert_array_equal(torque, tr.torques['mass_flow'])


def test_independent_reader_rosbags_decodes_the_same_values(run):
    from rosbags.highlevel import AnyReader
    _, tr, path, _ = run
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if c.topic == '/refuel/euler_321']
        euler = np.array([[m.vector.x, m.vector.y, m.vector.z]
                          for m in (reader.deserialize(raw, c.msgtype)
                                    for c, _, raw in reader.messages(connections=conns))])
        frames = {reader.deserialize(raw, c.msgtype).header.frame_id
                  for c, _, raw in reader.messages(connections=conns)}
    np.testing.assert_array_equal(euler, tr.euler_321)
    assert frames == {'lvlh'}
    with AnyReader([Path(path) / 'oe_0.mcap']) as reader:  # a bare .mcap opens too
        assert len(list(reader.messages())) == sum(1 for _ in BagReader(path).raw_messages())


def test_log_stores_the_scenario_so_it_can_be_rebuilt(run):
    scenario, _, path, _ = run
    text = BagReader(path).scenario_text
    assert text == scenario.text
    assert parse_scenario(text, 'from log') .bodies == scenario.bodies


def test_existing_log_directory_is_not_overwritten(run, tmp_path):
    scenario, tr, path, _ = run
    with pytest.raises(RefuelError, match='already exists'):
        write_trajectory(path, tr, scenario)


def test_truncated_log_gives_a_clear_error(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(b'\x89MCAP0\r\n' + b'\0' * 40)
    with pytest.raises(RefuelError, match='not a complete MCAP file'):
        BagReader(bad)


def test_an_offline_log_reports_diagnostics_every_second_and_a_planned_finish_is_ok(
        tmp_path):
    """As sim_node: one status per second of sim time, so a viewer's diagnostics panel (5 s
    stale timeout) shows the run at any time; the 14.5 kg the scenario asks for reached is
    OK, not a WARN."""
    from refuel_ros.cli import main
    path = tmp_path / 'full'
    assert main(['simulate', 'oe_astro_nextsat', '--duration', '2000', '--out', str(path)]) == 0
    statuses = [(t_ns, msg.status[0]) for _, t_ns, msg in BagReader(path).messages(
        ['/diagnostics'])]
    assert [t for t, _ in statuses] == [k * 1_000_000_000 for k in range(2001)]
    first, last = statuses[0][1], statuses[-1][1]
    values = {kv.key: kv.value for kv in last.values}
    assert last.name == 'refuel_ros: refuel simulate' and last.hardware_id == 'oe_astro_nextsat'
    assert (first.level, first.message) == (0, 'running')
    assert (last.level, last.message) == (0, 'transfer done: amount transferred')
    assert values['flow_stop_reason'] == 'amount transferred'
    assert float(values['transferred_kg']) == pytest.approx(14.5)
    stop = next(t for t, s in statuses if s.message != 'running')  # 14.5 kg at 0.01 kg/s
    assert stop == 1450 * 1_000_000_000


def test_a_transfer_cut_short_is_a_warning(tmp_path):
    """The donor runs dry before the amount: WARN, naming why."""
    from refuel_ros.cli import main
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data['transfer']['amount'] = 1000.0  # more than the receiver holds
    path = tmp_path / 'short.yaml'
    path.write_text(yaml.safe_dump(data))
    assert main(['simulate', str(path), '--duration', '3000', '--out',
                 str(tmp_path / 'log')]) == 0
    (_, _, msg), = list(BagReader(tmp_path / 'log').messages(['/diagnostics']))[-1:]
    assert msg.status[0].level == 1 and msg.status[0].message.startswith('flow stopped: ')


def test_euler_angles_are_continuous_and_still_the_attitude(tmp_path):
    """refuel/euler_321 through a spin of several turns: no step of 2π (a comb in a plot),
    and the angles still give the recorded attitude (rotation built independently)."""
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data['attitude'] = {'frame': 'eci', 'euler_321_deg': [10.0, 20.0, 30.0],
                        'angular_velocity': [0.003, 0.0, 0.05]}  # 8 turns in 1000 s
    for key in ('orbit', 'environment'):  # no orbit: the angles are of stack in eci
        data.pop(key, None)
    scenario = parse_scenario(yaml.safe_dump(data), source='<euler test>')
    tr = Simulator(scenario).advance(1000.0, 1.0)
    write_trajectory(tmp_path / 'spin', tr, scenario)
    bag = BagReader(tmp_path / 'spin')
    euler = [m for _, _, m in bag.messages(['/refuel/euler_321'])]
    assert {m.header.frame_id for m in euler} == {'eci'}
    angles = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in euler])
    quats = np.array([[m.quaternion.w, m.quaternion.x, m.quaternion.y, m.quaternion.z]
                      for _, _, m in bag.messages(['/refuel/attitude'])])
    assert np.abs(np.diff(angles, axis=0)).max() < 0.5  # rad per 1 s sample: no wraps
    assert np.ptp(angles[:, 2]) > 6 * np.pi  # yaw ran on through several turns
    for (roll, pitch, yaw), (w, x, y, z) in zip(angles[::50], quats[::50]):
        c, s = np.cos, np.sin
        rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
        ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
        rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
        r_q = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(rz @ ry @ rx, r_q, atol=1e-9)
