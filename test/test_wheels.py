"""Reaction wheels (issue 11): the gyrostat term, limits and friction, commands and outputs.

Oracles, derived here and not taken from the code: the system's momentum about its COM is
conserved under internal torques (motor and friction act between rotor and structure); about
a principal axis, H_z = I_zz ω + J Ω and the rotor's axial balance J (ω̇ + Ω̇) = u − f give
closed forms for the body and wheel rates, even while I_zz(t) changes with a transfer.
"""
import math

import numpy as np
import pytest
import yaml

from refuel_ros.actuators.wheels import FRICTION_SPEED, TAPER, friction_torque, motor_torque
from refuel_ros.commands import Commands
from refuel_ros.simulation import Simulator, rhs
from refuel_ros.errors import InputError, ScenarioError
from refuel_ros.scenario import parse_scenario

from test_line_momentum import _scenario as line_scenario


def wheel(name, axis, inertia=0.05, max_torque=0.2, max_speed=600.0, initial_speed=0.0,
          **friction):
    spec = {'name': name, 'axis': list(axis), 'inertia': inertia, 'max_torque': max_torque,
            'max_speed': max_speed, 'initial_speed': initial_speed}
    if friction:
        spec['friction'] = friction
    return spec


def with_wheels(scenario, wheels, **changes):
    data = yaml.safe_load(scenario.text)
    data['actuators'] = {'reaction_wheels': wheels}
    for key, value in changes.items():
        section, _, field = key.partition('.')
        data[section][field] = value
    return parse_scenario(yaml.safe_dump(data), '<wheels test>')


def pyramid():
    """Three axis wheels and a skewed fourth, spinning, with friction."""
    skew = (1.0, 1.0, 1.0)
    return [wheel('rw_x', (1, 0, 0), initial_speed=100.0, coulomb=1e-3, viscous=1e-5),
            wheel('rw_y', (0, 1, 0), initial_speed=-50.0, coulomb=1e-3, viscous=1e-5),
            wheel('rw_z', (0, 0, 1), initial_speed=30.0),
            wheel('rw_s', skew, inertia=0.02, initial_speed=-200.0, viscous=2e-5)]


def principal_z(rate=0.0, **spec):
    """The two-box line-test stack with a straight on-axis line: I stays diagonal, and a
    wheel about z acts on a principal axis at every fill."""
    base = line_scenario(rate=rate, omega=(0.0, 0.0, 0.0),
                         line=((-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)), line_mass=0.0)
    return with_wheels(base, [wheel('rw_z', (0, 0, 1), **spec)])


def izz(sim):
    return sim.sample().inertia[2][2]


def test_momentum_conserved_with_wheels_commanded_friction_and_transfer():
    """Off-axis line, 3-axis tumble, four wheels spinning with friction and commanded, a flow
    step mid-run (an impulse): |H(t) − H(0)| ≤ 1e-9 |H(0)|, RK4 and adaptive."""
    sc = with_wheels(line_scenario(omega=(0.01, -0.02, 0.03)), pyramid())
    for integrate in ('rk4', 'adaptive'):
        sim = Simulator(sc)
        h0 = np.array(sim.sample().angular_momentum)
        sim.set_wheel_torques((0.1, -0.15, 0.05, 0.2))
        if integrate == 'rk4':
            hs = []
            for k in range(2000):
                if k == 1000:
                    sim.set_flow_rate(-3.0)
                    sim.set_wheel_torques((-0.2, 0.1, 0.0, -0.05))
                sim.step(0.01)
                hs.append(sim.sample().angular_momentum)
        else:
            hs = list(sim.advance(10.0, 0.5).angular_momentum)
            sim.set_flow_rate(-3.0)
            sim.set_wheel_torques((-0.2, 0.1, 0.0, -0.05))
            hs += list(sim.advance(10.0, 0.5).angular_momentum)
        drift = np.linalg.norm(np.array(hs) - h0, axis=1).max() / np.linalg.norm(h0)
        assert drift <= 1e-9, (integrate, drift)
        assert abs(sim.wheel_speeds[0] - 100.0) > 1.0  # the wheels did spin up and down


def test_wheel_torque_step_about_principal_axis_gives_closed_form_rates():
    """From rest, u about principal z: H_z = I_zz ω + J Ω = 0 and J (ω + Ω) = u t, so
    ω(t) = −u t / (I_zz(t) − J) and Ω(t) = u t / J − ω(t); with and without a transfer."""
    u, j = 0.1, 0.05
    for rate in (0.0, 2.0):
        sim = Simulator(principal_z(rate=rate, inertia=j))
        sim.set_wheel_torques((u,))
        for k in range(1, 101):
            sim.step(0.1)
            t = 0.1 * k
            omega = -u * t / (izz(sim) - j)
            assert sim.omega[2] == pytest.approx(omega, rel=1e-9, abs=1e-15)
            assert sim.wheel_speeds[0] == pytest.approx(u * t / j - omega, rel=1e-9)
        assert abs(sim.omega[:2]).max() < 1e-15
        if rate:
            assert sim.transferred == pytest.approx(20.0)


def test_rotor_angle_integrates_the_closed_form_speed():
    """θ(t) = ∫ Ω dt = u t² / (2 J) + u t² / (2 (I_zz − J)) from rest, no transfer; published
    wrapped to [−π, π]."""
    u, j = 0.1, 0.05
    sim = Simulator(principal_z(inertia=j))
    sim.set_wheel_torques((u,))
    sim.advance(10.0, 10.0)
    hand = u * 100.0 / (2 * j) + u * 100.0 / (2 * (izz(sim) - j))
    assert sim.wheel_angles[0] == pytest.approx(hand, rel=1e-9)
    assert sim.sample().wheel_angle[0] == pytest.approx(math.remainder(hand, 2 * math.pi),
                                                        abs=1e-8)


def test_command_clamped_to_max_torque():
    sim = Simulator(principal_z(inertia=0.05, max_torque=0.2))
    assert sim.set_wheel_torques((5.0,)) == (0.2,)
    sim.step(1.0)
    assert sim.omega[2] == pytest.approx(-0.2 / (izz(sim) - 0.05), rel=1e-9)
    assert sim.sample().wheel_torque == (0.2,)


def test_speed_limit_holds_the_wheel_where_the_fading_torque_meets_friction():
    """At full torque u the drive fades over the last TAPER of max_speed: the speed settles
    where u (Ω_max − Ω) / (TAPER Ω_max) = coulomb + viscous Ω (tanh ≈ 1 there)."""
    u, w_max, coulomb, viscous = 0.1, 100.0, 2e-3, 1e-4
    sim = Simulator(principal_z(inertia=0.01, max_torque=u, max_speed=w_max,
                                coulomb=coulomb, viscous=viscous))
    sim.set_wheel_torques((u,))
    for _ in range(3000):
        sim.step(0.01)
    band = TAPER * w_max
    settled = (u * w_max / band - coulomb) / (u / band + viscous)
    assert sim.wheel_speeds[0] == pytest.approx(settled, rel=1e-9)
    assert sim.wheel_speeds[0] < w_max
    applied = sim.sample().wheel_torque[0]
    assert applied == pytest.approx(coulomb + viscous * settled, rel=1e-6)


def test_friction_spins_the_wheel_down_at_the_hand_rate():
    """No command: Ω̇ = −f(Ω) I_zz / (J (I_zz − J)) (H_z conserved, rotor balance). Viscous
    alone decays exponentially; Coulomb alone (far from standstill) linearly."""
    j, w0 = 0.05, 300.0
    sim = Simulator(principal_z(inertia=j, initial_speed=w0, viscous=1e-3))
    k_rate = 1e-3 * izz(sim) / (j * (izz(sim) - j))
    sim.advance(60.0, 60.0)
    assert sim.wheel_speeds[0] == pytest.approx(w0 * math.exp(-k_rate * 60.0), rel=1e-8)
    sim = Simulator(principal_z(inertia=j, initial_speed=w0, coulomb=5e-3))
    slope = 5e-3 * izz(sim) / (j * (izz(sim) - j))
    sim.advance(60.0, 60.0)
    assert sim.wheel_speeds[0] == pytest.approx(w0 - slope * 60.0, rel=1e-8)


def test_drive_and_friction_functions_against_hand_values():
    assert motor_torque(0.5, 10.0, 0.2, 100.0) == 0.2
    assert motor_torque(-0.5, 10.0, 0.2, 100.0) == -0.2
    assert motor_torque(0.1, 99.5, 0.2, 100.0) == pytest.approx(0.1 * 0.5)  # half the band
    assert motor_torque(0.1, 100.0, 0.2, 100.0) == 0.0
    assert motor_torque(-0.1, 100.0, 0.2, 100.0) == -0.1  # braking is never limited
    assert friction_torque(50.0, 2e-3, 1e-4) == pytest.approx(2e-3 + 5e-3)
    assert friction_torque(-50.0, 2e-3, 0.0) == pytest.approx(-2e-3)
    assert friction_torque(FRICTION_SPEED, 1.0, 0.0) == pytest.approx(math.tanh(1.0))
    assert friction_torque(0.0, 1.0, 1.0) == 0.0


def test_wheel_energy_and_reset():
    """Kinetic energy with spinning rotors: ½ωᵀI_Cω + Σ J Ω e·ω + ½ J Ω²; reset restores the
    initial speeds and drops the command."""
    sc = with_wheels(line_scenario(omega=(0.01, -0.02, 0.03)), pyramid())
    sim = Simulator(sc)
    s = sim.sample()
    w = np.array(s.omega)
    hand = 0.5 * w @ np.array(s.inertia) @ w
    for spec, speed in zip(sc.wheels, s.wheel_speed):
        hand += spec.inertia * speed * float(np.dot(spec.axis, w)) \
            + 0.5 * spec.inertia * speed ** 2
    assert s.kinetic_energy == pytest.approx(hand, rel=1e-12)
    sim.set_wheel_torques((0.1, 0.1, 0.1, 0.1))
    sim.step(1.0)
    sim.reset()
    assert tuple(sim.wheel_speeds) == (100.0, -50.0, 30.0, -200.0)
    assert sim.wheels.commanded == (0.0,) * 4


def test_commands_rules_for_wheel_torques():
    sim = Simulator(with_wheels(line_scenario(), pyramid()))
    c = Commands(sim, max_torque=10.0, control_timeout=0.5, lockstep=False)
    assert c.wheel_torques(['rw_y'], [0.05], 0) is None
    assert sim.wheels.commanded == (0.0, 0.05, 0.0, 0.0)
    assert c.wheel_torques(['rw_x', 'rw_s'], [1.0, -0.1], 0)[0] == 'wheel_torque_saturated'
    assert sim.wheels.commanded == (0.2, 0.05, 0.0, -0.1)  # rw_y keeps its command
    assert c.wheel_torques(['nope'], [0.1], 0)[0] == 'unknown_wheel'
    assert c.wheel_torques(['rw_x', 'rw_x'], [0.1, 0.1], 0)[0] == 'wrong_size'
    assert c.wheel_torques(['rw_x'], [0.1, 0.2], 0)[0] == 'wrong_size'
    assert c.wheel_torques(['rw_x'], [math.nan], 0)[0] == 'non_finite_wheel_torque'
    assert c.wheel_torques(['rw_x'], [1e308 * 10], 0)[0] == 'non_finite_wheel_torque'
    assert sim.wheels.commanded == (0.2, 0.05, 0.0, -0.1)  # rejections change nothing
    assert c.rejected == {'unknown_wheel': 1, 'wrong_size': 2, 'non_finite_wheel_torque': 2}
    for _ in range(60):
        c.before_step()
        sim.step(0.01)
    assert sim.wheels.commanded == (0.0,) * 4 and c.controller == 'stale'
    bare = Commands(Simulator(line_scenario()), 10.0, 0.5, False)
    assert bare.wheel_torques(['rw_x'], [0.1], 0)[0] == 'no_wheels'
    with pytest.raises(InputError, match='no reaction wheels'):
        Simulator(line_scenario()).set_wheel_torques((0.1,))


def test_lockstep_takes_every_command_stamped_for_the_awaited_step():
    sim = Simulator(with_wheels(line_scenario(), pyramid()))
    c = Commands(sim, 10.0, 0.0, lockstep=True)
    c.awaiting = 0
    assert c.wheel_torques(['rw_x'], [0.1], 5)[0] == 'lockstep_stamp_mismatch'
    assert c.wheel_torques(['rw_x'], [0.1], 0) is None and c.awaiting is None
    assert c.torque('stack', (0.0, 0.0, 0.1), 0) is None  # the same step: still applies
    assert sim.control_torque == (0.0, 0.0, 0.1)
    sim.step(0.01)
    c.awaiting = 10_000_000
    assert c.torque('stack', (0.0, 0.0, 0.2), 0)[0] == 'lockstep_stamp_mismatch'


@pytest.mark.parametrize('spec, problem', [
    ({'axis': [0, 0, 0]}, 'must not be zero'),
    ({'initial_speed': 700.0}, r'initial_speed: must be in \[-600, 600\]'),
    ({'inertia': -1.0}, r'inertia: must be in \(0, 1000\]'),
    ({'max_torque': math.inf}, 'max_torque: must be finite'),
    ({'friction': {'coulomb': 1.0}}, r'coulomb: must be in \[0, 0.2\]'),
    ({'friction': {'stiction': 1.0}}, 'unknown key'),
    ({'inertia': 400.0}, "spin inertia is part of the bodies' inertia"),
])
def test_bad_wheels_are_refused_with_the_key(spec, problem):
    bad = dict(wheel('rw', (1, 0, 0)), **spec)
    with pytest.raises(ScenarioError, match=problem):
        with_wheels(line_scenario(), [bad])


def test_duplicate_wheel_names_refused():
    with pytest.raises(ScenarioError, match='duplicate wheel name'):
        with_wheels(line_scenario(), [wheel('rw', (1, 0, 0)), wheel('rw', (0, 1, 0))])


def test_set_state_checks_wheel_speeds():
    sim = Simulator(with_wheels(line_scenario(), pyramid()))
    sim.set_state(wheel_speeds=(1.0, 2.0, 3.0, 4.0))
    assert tuple(sim.wheel_speeds) == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(InputError, match='beyond its max_speed'):
        sim.set_state(wheel_speeds=(1.0, 2.0, 3.0, 4000.0))
    with pytest.raises(InputError, match='4 finite numbers'):
        sim.set_state(wheel_speeds=(1.0, 2.0, math.nan, 4.0))


def joint_command(names, efforts, ns):
    from sensor_msgs.msg import JointState
    msg = JointState(name=list(names), effort=[float(e) for e in efforts])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


@pytest.mark.ros
def test_node_wheel_commands_in_lockstep_publish_wheel_state_and_resimulate(harness, tmp_path):
    """A controller answering every step on refuel/wheel_cmd only: the node steps in
    lockstep, refuel/wheels follows the closed form, and refuel resim reproduces the log."""
    from sensor_msgs.msg import JointState

    from refuel_ros.resim import resimulate
    from ros_harness import stamp
    u, j, steps = 0.1, 0.05, 60
    path = tmp_path / 'wheels.yaml'
    path.write_text(principal_z(rate=2.0, inertia=j).text)
    log = tmp_path / 'log'
    h = harness(scenario=str(path), real_time_factor=0.0, lockstep=True, record=str(log))
    pub = h.publisher(JointState, 'refuel/wheel_cmd')
    answer = h.answering_with(pub, lambda ns: joint_command(['rw_z'], [u], ns))
    h.spin_until(lambda: answer() or h.node.steps >= steps)
    h.node.paused = True
    h.spin_until(lambda: len(h.received['refuel/wheels']) >= steps + 1, step=False)
    assert h.node.lockstep_timeouts == 0 and h.node.commands.received['wheels'] >= steps
    wheels = {stamp(m): m for m in h.received['refuel/wheels']}
    last = wheels[round(steps * 1e7)]
    assert list(last.name) == ['rw_z'] and last.header.frame_id == 'stack'
    assert last.position[0] == pytest.approx(h.node.sim.sample().wheel_angle[0], rel=1e-12)
    t = steps * 0.01
    omega = -u * t / (izz(h.node.sim) - j)
    assert last.velocity[0] == pytest.approx(u * t / j - omega, rel=1e-9)
    assert last.effort[0] == pytest.approx(u)
    h.node._publish_diagnostics()
    values = {kv.key: kv.value for kv in h.node.last_status.values}
    assert float(values['wheel_rw_z_speed_rad_s']) == pytest.approx(last.velocity[0])
    assert values['received_wheels'] == str(h.node.commands.received['wheels'])
    h.node.close()  # finalises the recording (the fixture closes the rest)
    deviations, what = resimulate(log)
    assert 'sim_node' in what
    assert all(d.unmatched == 0 for d in deviations), deviations
    assert max(d.max_abs for d in deviations) == 0.0, deviations
    assert {d.topic for d in deviations} >= {'refuel/wheels'}


@pytest.mark.ros
def test_node_refuses_bad_wheel_commands_and_warns_near_saturation(harness, tmp_path):
    from sensor_msgs.msg import JointState
    path = tmp_path / 'wheels.yaml'
    path.write_text(principal_z(initial_speed=595.0).text)
    h = harness(scenario=str(path), real_time_factor=0.0, start_paused=True)
    pub = h.publisher(JointState, 'refuel/wheel_cmd')
    for names, efforts in ((['rw_q'], [0.1]), (['rw_z'], []), (['rw_z'], [math.inf]),
                           (['rw_z'], [1e308])):
        pub.publish(joint_command(names, efforts, 0))
    h.spin_until(lambda: h.node.commands.received['wheels'] == 4, step=False)
    assert h.node.commands.rejected['unknown_wheel'] == 1
    assert h.node.commands.rejected['wrong_size'] == 1
    assert h.node.commands.rejected['non_finite_wheel_torque'] == 1
    assert h.node.commands.adjusted['wheel_torque_saturated'] == 1
    assert h.node.sim.wheels.commanded == (0.2,)
    h.node._publish_diagnostics()
    assert 'wheels near saturation: rw_z' in h.node.last_status.message


def test_offline_log_carries_wheels_and_plots_them(tmp_path):
    from refuel_ros.analysis.arrays import load_log
    from refuel_ros.analysis.plots import run_figures
    from refuel_ros.log import write_trajectory
    from refuel_ros.scenario import load_scenario
    sim = Simulator(load_scenario('oe_astro_nextsat_gnc'))
    sim.set_wheel_torques((0.1, -0.1, 0.05, 0.0))
    tr = sim.advance(30.0, 1.0)
    write_trajectory(tmp_path / 'log', tr, sim.scenario)
    arrays = load_log(tmp_path / 'log')
    wheels = arrays['/refuel/wheels']
    assert wheels.labels == ('rw1', 'rw2', 'rw3', 'rw4') and wheels.frame_id == 'stack'
    assert np.array_equal(wheels.fields['velocity'], tr.wheel_speed)
    assert np.array_equal(wheels.fields['effort'], tr.wheel_torque)
    assert np.array_equal(wheels.fields['position'], tr.wheel_angle)
    figure = next(f for f in run_figures(arrays) if f.name == 'wheels')
    assert [len(p.series) for p in figure.panels] == [4, 4]


@pytest.mark.parametrize('name', ['oe_astro_nextsat_gnc', 'wheels_torque_free'])
def test_gyrostat_shortcut_equals_the_coupled_rows(name):
    """The wheels-only derivative (rates with I_C − Σ J e eᵀ) against the general coupled
    solve of dynamics/parts.py, at states with the wheels spinning and commanded."""
    from refuel_ros.scenario import load_scenario
    if name.startswith('oe'):  # without its thrusters (they make it an open system)
        data = yaml.safe_load(load_scenario(name).text)
        del data['actuators']['thrusters']
        sc = parse_scenario(yaml.safe_dump(data), name)
    else:
        sc = with_wheels(line_scenario(omega=(0.01, -0.02, 0.03),
                                       line=((-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)),
                                       line_mass=0.0), pyramid())
    sim = Simulator(sc)
    assert sim._gyrostat
    sim.set_wheel_torques((0.1, -0.15, 0.05, 0.2))
    sim.set_state(omega=(0.03, -0.01, 0.02), wheel_speeds=(300.0, -100.0, 50.0, 20.0))
    for _ in range(3):
        sim.step(0.5)
        state = sim._state
        short = rhs.gyrostat_derivative(sim, sim.t, state, sim.flow_rate)
        full = rhs.coupled(sim, sim.t, state, sim.flow_rate, 0.0)
        assert np.allclose(short, full, rtol=1e-12, atol=1e-15)


def test_friction_too_fast_for_any_step_is_refused_and_a_long_step_warned():
    from refuel_ros.actuators.wheels import friction_time, step_problem
    with pytest.raises(ScenarioError, match='friction stops this rotor within'):
        with_wheels(line_scenario(), [wheel('rw', (1, 0, 0), inertia=1e-6, max_torque=0.2,
                                            coulomb=1e-3)])
    sc = with_wheels(line_scenario(), [wheel('rw', (1, 0, 0), inertia=1e-3, viscous=0.1)])
    assert friction_time(sc.wheels[0]) == pytest.approx(1e-2)
    assert 'shorter than two steps' in step_problem(sc.wheels, 0.01)
    assert step_problem(sc.wheels, 0.001) is None


def test_empty_and_hostile_wheel_commands():
    sim = Simulator(with_wheels(line_scenario(), pyramid()))
    c = Commands(sim, max_torque=10.0, control_timeout=0.5, lockstep=False)
    assert c.wheel_torques([], [], 0)[0] == 'wrong_size'  # would keep a command alive
    kind, text = c.wheel_torques(['x' * 1_000_000], [0.1], 0)
    assert kind == 'unknown_wheel' and len(text) < 400


def test_ragged_wheel_commands_load_as_arrays(tmp_path):
    """A log whose wheel commands name different wheels (as the rules allow) loads: one column
    per wheel, NaN where a command does not name it."""
    from refuel_ros.analysis.arrays import load_log
    from refuel_ros.log import BagWriter, types
    cls = types.message_classes()

    def msg(names, efforts, ns):
        stamp = cls['builtin_interfaces/msg/Time'](sec=0, nanosec=ns)
        return cls['sensor_msgs/msg/JointState'](
            header=cls['std_msgs/msg/Header'](stamp=stamp, frame_id=''), name=list(names),
            position=np.zeros(0), velocity=np.zeros(0), effort=np.array(efforts, dtype=float))
    with BagWriter(tmp_path / 'log') as bag:
        bag.add_topic('/refuel/wheel_cmd', 'sensor_msgs/msg/JointState')
        for ns, (names, efforts) in enumerate(((['a', 'b'], [0.1, 0.2]), (['b'], [0.3]),
                                               (['c', 'a'], [0.4, 0.5]))):
            bag.write('/refuel/wheel_cmd', ns, types.serialize(
                msg(names, efforts, ns), 'sensor_msgs/msg/JointState'))
    arrays = load_log(tmp_path / 'log')['/refuel/wheel_cmd']
    assert arrays.labels == ('a', 'b', 'c')
    assert np.array_equal(arrays.fields['effort'], np.array(
        [[0.1, 0.2, np.nan], [np.nan, 0.3, np.nan], [0.5, np.nan, 0.4]]), equal_nan=True)
