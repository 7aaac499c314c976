"""RCS thrusters that burn propellant: the stack as an open system (issue 11, docs/physics.md
§ Open system).

Oracles derived here: the COM of what is left, c(t) = (M₀ c₀ − b(t) r_k) / (M₀ − b(t)), and the
thrust's torque about it; the propellant ∫ F dt / (Isp g₀); the momentum balance
d(R H)/dt = R (Σ ρ_j × F_j − Σ ṁ_j ρ_j × (ω × ρ_j) − ċ × Σ ṁ_j ρ_j), its right-hand side
rebuilt in the test from the sampled state and the scenario's geometry; and the closed form of
jet damping alone, ω(t) = ω₀ exp(−2 ṁ a² t / I_zz), for a radial pair at the COM.
"""
import math

import numpy as np
import pytest
import yaml
from scipy.integrate import simpson

from refuel_ros.actuators.thrusters import G0
from refuel_ros.commands import Commands
from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.rotation import quat_to_matrix
from refuel_ros.errors import InputError, ScenarioError
from refuel_ros.scenario import load_scenario, parse_scenario

from helpers import two_tank

RCS_TANK = (-1.2, 0.3, 0.2)  # off every axis: the burn moves the COM in 3-D


def thruster(name, position, direction, thrust=10.0, isp=220.0, **extra):
    return dict(name=name, body='hub', position=[float(c) for c in position],
                direction=list(direction), thrust=thrust, isp=isp, tank='rcs', **extra)


def with_rcs(scenario, thrusters, tank=RCS_TANK, fuel=20.0, **changes):
    data = yaml.safe_load(scenario.text)
    data['tanks'].append({'name': 'rcs', 'body': 'hub', 'position': [float(c) for c in tank],
                          'capacity': 40.0, 'fuel': fuel, 'model': 'point'})
    data.setdefault('actuators', {})['thrusters'] = thrusters
    for key, value in changes.items():
        data[key] = value
    return parse_scenario(yaml.safe_dump(data), '<thrusters test>')


PAIR = [thruster('t1', (0.5, 1.0, 0.8), (1.0, 0.0, 0.0)),
        thruster('t2', (-0.5, -1.0, -0.8), (0.0, 1.0, 0.0), thrust=5.0, isp=200.0,
                 min_on_s=0.02)]


def stack(rate=0.0, omega=(0.01, 0.02, -0.01), **kw):
    return with_rcs(two_tank(rate=rate, omega=omega), PAIR, **kw)


def hand_com(sim, burned):
    """COM after burned kg left the RCS tank, from the parts (not the simulator's model)."""
    s0 = Simulator(sim.scenario).sample()
    m0, c0 = s0.mass, np.array(s0.com)
    return (m0 * c0 - burned * np.array(RCS_TANK)) / (m0 - burned)


def test_force_and_torque_act_about_the_moving_com():
    sim = Simulator(stack())
    sim.fire((10.0, 0.0))
    mdot = 10.0 / (220.0 * G0)
    for tr in (sim.advance(10.0, 1.0),):
        for i, t in enumerate(tr.t):
            c = hand_com(sim, mdot * t)
            assert np.allclose(tr.com[i], c, rtol=0, atol=1e-13)
            rho = np.array((0.5, 1.0, 0.8)) - c
            assert np.allclose(tr.torques['thrusters'][i], np.cross(rho, (-10.0, 0.0, 0.0)),
                               rtol=0, atol=1e-12)
            assert np.allclose(tr.forces['thrusters'][i], (-10.0, 0.0, 0.0), rtol=0, atol=0)
            assert tr.mass[i] == pytest.approx(Simulator(sim.scenario).mass - mdot * t,
                                               rel=1e-14)


def test_propellant_used_is_the_impulse_over_isp_g0_with_pwm_rules():
    """Pulses through the node's rules: an on-time beyond the step is cut to it, one below
    min_on_s is not fired; burned = Σ T t_on / (Isp g₀) exactly (to round-off)."""
    sim = Simulator(stack())
    c = Commands(sim, 10.0, 0.0, lockstep=False, step_s=0.1)
    on = [(0.05, 0.03), (0.2, 0.01), (0.0, 0.1), (0.07, 0.0)]
    fired = []
    for t1, t2 in on:
        c.thrusters(['t1', 't2'], [t1, t2], 0)
        fired.append((min(t1, 0.1), t2 if t2 >= 0.02 else 0.0))
        sim.step(0.1)
    hand = sum(t1 * 10.0 / (220.0 * G0) + t2 * 5.0 / (200.0 * G0) for t1, t2 in fired)
    assert 20.0 - sim.fuel[2] == pytest.approx(hand, rel=1e-12)
    assert c.adjusted['thruster_on_time_clamped'] == 1
    assert c.adjusted['thruster_below_min_on'] == 1
    assert sim.firings == 5


@pytest.mark.parametrize('name', ['oe_astro_nextsat_gnc'])
def test_the_built_in_thrusters_fire_at_sim_node_s_default_step(name):
    """Issue 22: at the node's default 100 Hz every on-time was cut to 0.01 s, shorter than
    the scenario's 20 ms min_on_s, so no thruster could ever fire. A full-step request fires
    every one; a step shorter than min_on_s is said at start (step_problem)."""
    from refuel_ros.actuators.thrusters import step_problem
    from refuel_ros.ros.sim_parameters import PARAMETERS
    scenario = load_scenario(name)
    step = 1.0 / PARAMETERS['rate_hz'][0]
    assert step_problem(scenario.rcs, step) is None
    sim = Simulator(scenario)
    c = Commands(sim, 10.0, 0.0, lockstep=False, step_s=step)
    names = [t.name for t in scenario.rcs]
    c.thrusters(names, [1.0] * len(names), 0)  # each asks for more than the step
    assert sim.firings == len(names) and c.adjusted['thruster_below_min_on'] == 0
    problem = step_problem(scenario.rcs, step / 2)
    assert problem.startswith('thrusters px1, px2') and 'can never fire' in problem


def _hand_rate(sim, sample, firing):
    """R (Σ ρ×F − Σ ṁ ρ×(ω×ρ) − ċ × Σ ṁ ρ) from one sample and the scenario's geometry."""
    c = np.array(sample.com)
    w = np.array(sample.omega)
    specs = sim.scenario.rcs
    tanks = sim.scenario.tanks
    pos = {t.name: np.array(t.position) for t in tanks}
    tr = sim.scenario.transfer
    drift = sample.flow_rate * (pos[tr.target] - pos[tr.source])
    out = np.zeros(3)
    flux = np.zeros(3)
    for spec, on in zip(specs, firing):
        if not on:
            continue
        mdot = spec.thrust / (spec.isp * G0)
        rho = np.array(spec.position) - c
        force = -spec.thrust * np.array(spec.direction)
        out += np.cross(rho, force) - mdot * np.cross(rho, np.cross(w, rho))
        flux += mdot * rho
        drift -= mdot * (pos[spec.tank] - c)
    out -= np.cross(drift / sample.mass, flux)
    return quat_to_matrix(np.array(sample.quaternion)) @ out


@pytest.mark.parametrize('flow', [0.0, 2.0])
def test_momentum_change_is_the_thrust_torque_with_the_jet_terms(flow):
    """Tumbling, wheels spinning, thrusters switching on and off at several instants (each an
    impulse of the feed lines' momentum), with and without a transfer: H(T) − H(0) equals the
    integral of the hand right-hand side between switches, to 1e-9 of |ΔH|."""
    base = stack(rate=flow)
    data = yaml.safe_load(base.text)
    data['actuators']['reaction_wheels'] = [
        {'name': 'rw', 'axis': [0.0, 0.6, 0.8], 'inertia': 0.05, 'max_torque': 0.2,
         'max_speed': 600.0, 'initial_speed': 200.0}]
    sim = Simulator(parse_scenario(yaml.safe_dump(data)))
    sim.set_wheel_torques((0.1,))
    h0 = np.array(sim.sample().angular_momentum)
    integral = np.zeros(3)
    for on_times, span in (((3.0, 1.2), 3.0), ((0.0, 2.5), 2.5), ((1.7, 0.4), 2.0)):
        sim.fire(on_times)
        edges = sorted({0.0, span} | {t for t in on_times if 0.0 < t < span})
        for a, b in zip(edges, edges[1:]):
            firing = tuple(t > a for t in on_times)
            tr = sim.advance(b - a, (b - a) / 1000)  # Simpson: h⁴ ω⁴ ≪ 1e-9
            rates = np.array([_hand_rate(sim, tr.sample(i), firing) for i in range(len(tr))])
            integral += simpson(rates, x=tr.t, axis=0)
    dh = np.array(sim.sample().angular_momentum) - h0
    assert np.linalg.norm(dh) > 1.0
    assert np.linalg.norm(dh - integral) <= 1e-9 * np.linalg.norm(dh)


def test_jet_damping_alone_decays_the_spin_as_the_closed_form():
    """A radial pair at ±a x̂ from the COM, fed by a tank at the COM, exhausting outward: no
    torque, no COM motion, I_zz unchanged; only jet damping acts, I ω̇ = −2 ṁ a² ω, so
    ω(t) = ω₀ exp(−2 ṁ a² t / I_zz)."""
    base = two_tank(rate=0.0, omega=(0.0, 0.0, 0.5))
    c0 = np.array(Simulator(base).sample().com)
    a = 1.5
    pair = [thruster('out+', c0 + (a, 0.0, 0.0), (1.0, 0.0, 0.0), thrust=20.0, isp=100.0),
            thruster('out-', c0 - (a, 0.0, 0.0), (-1.0, 0.0, 0.0), thrust=20.0, isp=100.0)]
    sim = Simulator(with_rcs(base, pair, tank=tuple(c0)))
    izz = sim.sample().inertia[2][2]
    sim.fire((30.0, 30.0))
    tr = sim.advance(30.0, 5.0)
    mdot = 20.0 / (100.0 * G0)
    hand = 0.5 * np.exp(-2.0 * mdot * a * a * tr.t / izz)
    assert np.allclose(tr.omega[:, 2], hand, rtol=1e-9, atol=0)
    assert np.allclose(tr.inertia[:, 2, 2], izz, rtol=1e-13)
    assert hand[-1] < 0.5 * (1.0 - 1e-3)  # it does damp


def test_a_tank_running_dry_stops_its_thrusters_at_the_exact_mass():
    sim = Simulator(stack(fuel=0.05))
    sim.fire((100.0, 100.0))
    sim.advance(20.0, 10.0)  # dry at 6.9 s, on-times of 100 s
    assert sim.fuel[2] == 0.0 and sim.rcs.firing == [False, False]
    assert sim.rcs_events and "'rcs' empty" in sim.rcs_events[0][1]
    mdot = 10.0 / (220.0 * G0) + 5.0 / (200.0 * G0)
    assert sim.rcs_events[0][0] == pytest.approx(0.05 / mdot, rel=1e-9)
    assert sim.fire((0.1, 0.1)) == (0.0, 0.0)  # nothing left to fire


def test_commands_rules_for_thrusters():
    sim = Simulator(stack())
    c = Commands(sim, 10.0, 0.0, lockstep=False, step_s=0.1)
    for names, times, reason in ((['t9'], [0.1], 'unknown_thruster'),
                                 (['t1', 't1'], [0.1, 0.1], 'wrong_size'),
                                 (['t1'], [0.1, 0.2], 'wrong_size'),
                                 (['t1'], [math.nan], 'non_finite_on_time'),
                                 (['t1'], [-0.01], 'negative_on_time')):
        assert c.thrusters(names, times, 0)[0] == reason
    assert sim.firings == 0 and c.rejected['wrong_size'] == 2
    assert c.thrusters(['t2'], [1e308], 0)[0] == 'thruster_on_time_clamped'
    assert sim.firing_plan == [(1, pytest.approx(0.1))]
    bare = Commands(Simulator(two_tank()), 10.0, 0.0, False, step_s=0.1)
    assert bare.thrusters(['t1'], [0.1], 0)[0] == 'no_thrusters'
    with pytest.raises(InputError, match='no thrusters'):
        Simulator(two_tank()).fire((0.1,))


@pytest.mark.parametrize('change, problem', [
    (lambda d: d['actuators']['thrusters'][0].update(tank='donor'), 'feeds the transfer'),
    (lambda d: d['actuators']['thrusters'][0].update(tank='nope'), 'no tank named'),
    (lambda d: d['actuators']['thrusters'][0].update(body='nope'), 'no body named'),
    (lambda d: d['actuators']['thrusters'][0].update(isp=0.0), r'isp: must be in \(0'),
    (lambda d: d['actuators']['thrusters'][0].update(direction=[0, 0, 0]), 'must not be zero'),
    (lambda d: d['actuators']['thrusters'][1].update(name='t1'), 'duplicate thruster name'),
    (lambda d: d['tanks'][0].update(slosh={'mass_fraction': 0.3, 'frequency_hz': 0.5}),
     'with slosh masses in the scenario are not supported yet'),
])
def test_bad_thrusters_are_refused_with_the_key(change, problem):
    data = yaml.safe_load(stack().text)
    change(data)
    with pytest.raises(ScenarioError, match=problem):
        parse_scenario(yaml.safe_dump(data), '<bad thrusters>')


def test_gnc_scenario_thrusters_detumble_offline_and_report_propellant():
    from refuel_ros.runs import simulate
    sim = Simulator(load_scenario('oe_astro_nextsat_gnc'))
    loop = {'controller': 'pd', 'actuator': 'thrusters', 'feedback': 'truth', 'kp': 2.0,
            'kd': 200.0, 'k_null': 0.1, 'control_hz': 10.0, 'max_control_torque': 10.0}
    run = simulate(sim, 60.0, 1.0, 0.1, 1e-11, lambda d, t: None, loop)
    w = np.linalg.norm(run.trajectory.omega, axis=1)
    assert w[-1] < 0.25 * w[0]
    values = run.effort.values(thrusters=True)
    assert values['propellant_kg'] == pytest.approx(30.0 - sim.fuel[2], rel=1e-12)
    assert values['firings'] == sim.firings > 0


@pytest.mark.ros
def test_node_fires_thrusters_in_lockstep_and_resimulates(harness, tmp_path):
    """refuel/thruster_cmd answering every step over DDS: the node burns exactly the
    commanded impulse, publishes refuel/torque/thrusters and jet_damping, counts firings and
    propellant on /diagnostics, and its recording resimulates with zero deviation."""
    from sensor_msgs.msg import JointState

    from refuel_ros.resim import resimulate
    path = tmp_path / 'rcs.yaml'
    path.write_text(stack().text)
    log = tmp_path / 'log'
    h = harness(scenario=str(path), real_time_factor=0.0, lockstep=True, rate_hz=20.0,
                record=str(log))
    pub = h.publisher(JointState, 'refuel/thruster_cmd')
    sent = []

    def command(ns):  # t2 alternately below and above its 20 ms minimum on-time
        sent.append(ns)
        out = JointState(name=['t1', 't2'], effort=[0.03, 0.01 if len(sent) % 2 else 0.05])
        out.header.stamp.sec, out.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        return out
    answer = h.answering_with(pub, command)
    h.spin_until(lambda: answer() or h.node.steps >= 40)
    h.node.paused = True
    assert h.node.lockstep_timeouts == 0
    steps = h.node.steps
    t2_fired = sum(1 for k in range(1, steps + 1) if k % 2 == 0)  # 0.01 s < min_on 0.02
    hand = steps * 0.03 * 10.0 / (220.0 * G0) + t2_fired * 0.05 * 5.0 / (200.0 * G0)
    assert 20.0 - h.node.sim.fuel[2] == pytest.approx(hand, rel=1e-12)
    h.node._publish_diagnostics()
    values = {kv.key: kv.value for kv in h.node.last_status.values}
    assert float(values['effort_propellant_kg']) == pytest.approx(hand, rel=1e-9)
    assert int(values['effort_firings']) == steps + t2_fired
    assert int(values['thruster_below_min_on']) == steps - t2_fired
    h.spin_until(lambda: len(h.received['refuel/torque/jet_damping']) > steps, step=False)
    h.node.close()
    deviations, _ = resimulate(log)
    assert max(d.max_abs for d in deviations) == 0.0
    assert all(d.unmatched == 0 for d in deviations)
    topics = {d.topic for d in deviations}
    assert {'refuel/torque/thrusters', 'refuel/torque/jet_damping'} <= topics


def test_plumes_of_firing_rcs_thrusters_impinge_on_the_other_body():
    """With plume: true, a firing RCS thruster's plume pushes on the other body's facets (the
    impingement model of the scheduled thrusters), and only while it fires."""
    from helpers import mission
    from refuel_ros.environment.plume import impingement_force_torque
    from refuel_ros.environment.facets import body_facets
    data = yaml.safe_load(mission('oe_astro_nextsat').text)
    data['environment']['plume'] = True
    data['tanks'].append({'name': 'rcs', 'body': 'astro', 'model': 'point',
                          'position': [-0.9, 0.0, 0.0], 'capacity': 10.0, 'fuel': 5.0})
    data['actuators'] = {'thrusters': [  # on ASTRO's +x face, exhausting onto NextSat
        {'name': 'aft', 'body': 'astro', 'position': [0.0, 0.7, 0.0],
         'direction': [1.0, 0.0, 0.0], 'thrust': 2.0, 'isp': 220.0, 'tank': 'rcs'}]}
    sim = Simulator(parse_scenario(yaml.safe_dump(data), '<plume test>'))
    still = sim.sample()
    assert still.torques['plume'] == (0.0, 0.0, 0.0)
    sim.fire((1.0,))
    s = sim.sample()
    hand_f, hand_tau = impingement_force_torque(sim.scenario.rcs, body_facets(
        sim.scenario.bodies), s.com)
    assert np.linalg.norm(hand_f) > 0.0
    assert np.allclose(s.forces['plume'], hand_f, rtol=0, atol=1e-15)
    assert np.allclose(s.torques['plume'], hand_tau, rtol=0, atol=1e-15)
