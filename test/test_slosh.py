"""Slosh as equivalent spring-mass-dampers (issue 10, docs/physics.md §Slosh).

Oracles: the small-oscillation frequency of a free stack from a two-body momentum
elimination written here, the energy identities dE/dt = ω·τ (undamped) and −Σ c σ̇² (damped),
and the major-axis rule (a prolate stack spinning about its minor axis with damped slosh
nutates more and more; without slosh its nutation stays put).
"""
import numpy as np
import pytest
import yaml

from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.rotation import quat_to_matrix
from refuel_ros.messages import SLOSH
from refuel_ros.scenario import ScenarioError, load_scenario, scenario_from_dict

M_A, M_B, A_EDGE, B_EDGE = 300.0, 200.0, 2.0, 1.5
FUEL_D, FUEL_R = 800.0, 200.0
P_D, P_R = np.array([-2.0, 0.0, 0.0]), np.array([2.0, 0.5, -0.3])  # receiver off the axis


def _stack(slosh, omega=(0.0, 0.0, 0.0), rate=0.0):
    return scenario_from_dict({
        'version': 1, 'name': 'slosh_test',
        'bodies': [{'name': 'a', 'mass': M_A, 'shape': {'type': 'box', 'size': [A_EDGE] * 3},
                    'position': [-2.0, 0.0, 0.0]},
                   {'name': 'b', 'mass': M_B, 'shape': {'type': 'box', 'size': [B_EDGE] * 3},
                    'position': [2.0, 0.0, 0.0]}],
        'tanks': [{'name': 'donor', 'body': 'a', 'position': P_D.tolist(), 'capacity': 1000.0,
                   'fuel': FUEL_D},
                  {'name': 'receiver', 'body': 'b', 'position': P_R.tolist(),
                   'capacity': 1000.0, 'fuel': FUEL_R, 'slosh': slosh}],
        'transfer': {'from': 'donor', 'to': 'receiver', 'rate': rate, 'max_rate': 5.0},
        'attitude': {'frame': 'eci', 'angular_velocity': list(omega)}})


def _effective_mass(m, axis):
    """Kinetic energy per ½ σ̇² of the free, non-rotating stack: the rest of the stack (rigid
    body R) recoils so that linear and angular momentum stay zero. Solved as two bodies."""
    parts = [(M_A, np.array([-2.0, 0, 0]), M_A * A_EDGE ** 2 / 6.0 * np.eye(3)),
             (M_B, np.array([2.0, 0, 0]), M_B * B_EDGE ** 2 / 6.0 * np.eye(3)),
             (FUEL_D, P_D, np.zeros((3, 3))), (FUEL_R - m, P_R, np.zeros((3, 3)))]
    mass_r = sum(p[0] for p in parts)
    c_r = sum(p[0] * p[1] for p in parts) / mass_r
    j_r = sum(j + mk * (np.dot(p - c_r, p - c_r) * np.eye(3) - np.outer(p - c_r, p - c_r))
              for mk, p, j in parts)
    com = (mass_r * c_r + m * P_R) / (mass_r + m)
    d = P_R - c_r

    def skew(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    # unknowns u = (v_R, ω); particle velocity v_R + ω × d + e = v_R − [d×] ω + e
    a = np.zeros((6, 6))
    b = np.zeros(6)
    a[:3, :3] = (mass_r + m) * np.eye(3)
    a[:3, 3:] = -m * skew(d)
    b[:3] = -m * axis
    rho_r, rho_p = c_r - com, P_R - com
    a[3:, :3] = mass_r * skew(rho_r) + m * skew(rho_p)
    a[3:, 3:] = j_r - m * skew(rho_p) @ skew(d)
    b[3:] = -m * skew(rho_p) @ axis
    u = np.linalg.solve(a, b)
    v_r, w = u[:3], u[3:]
    v_p = v_r + np.cross(w, d) + axis
    return mass_r * v_r @ v_r + w @ j_r @ w + m * v_p @ v_p


def _zero_crossing_period(t, y):
    sign = np.signbit(y)
    k = np.flatnonzero(sign[1:] != sign[:-1])
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return 2.0 * np.mean(np.diff(crossings))


@pytest.mark.parametrize('axis', ['y', 'z'])
def test_small_oscillation_frequency_of_a_free_stack_matches_the_two_body_value(axis):
    """Free, non-rotating stack, slosh mass displaced 1 mm: its period is 2π √(m_eff / k),
    m_eff from zero linear and angular momentum (1e-4 relative)."""
    f_n = 0.2
    sim = Simulator(_stack({'mass_fraction': 0.4, 'frequency_hz': f_n, 'axes': [axis]}))
    sim.set_state(slosh=(1e-3, 0.0))
    tr = sim.advance(60.0, 0.01)
    m = 0.4 * FUEL_R
    e = np.array([0.0, 1.0, 0.0]) if axis == 'y' else np.array([0.0, 0.0, 1.0])
    k = m * (2.0 * np.pi * f_n) ** 2
    expected = 2.0 * np.pi * np.sqrt(_effective_mass(m, e) / k)
    period = _zero_crossing_period(tr.t, tr.slosh[:, 0])
    assert period == pytest.approx(expected, rel=1e-4)
    assert period < 0.999 / f_n  # the stack recoils and turns: m_eff < m, so not 1/f


def _energy(tr):
    return tr.kinetic_energy + tr.potential_energy


def _rate(y, dt):
    """Five-point central difference (error ~ dt⁴) at samples 2 .. n-3."""
    return (-y[4:] + 8.0 * y[3:-1] - 8.0 * y[1:-3] + y[:-4]) / (12.0 * dt)


def test_undamped_slosh_energy_rate_is_the_control_power():
    """ṁ = 0, undamped, a control torque on: dE/dt = ω·τ (five-point differences, 1e-6 of
    the largest power), while the slosh masses swing."""
    torque = np.array([1.0, -2.0, 0.5])
    sim = Simulator(_stack({'mass_fraction': 0.3, 'frequency_hz': 0.3, 'axes': ['y', 'z']},
                           omega=(0.01, -0.02, 0.03)))
    sim.set_control_torque(torque)
    dt = 0.01
    tr = sim.advance(30.0, dt)
    numeric = _rate(_energy(tr), dt)
    power = tr.omega[2:-2] @ torque
    assert np.abs(tr.slosh[:, :2]).max() > 1e-4
    assert np.abs(numeric - power).max() <= 1e-6 * np.abs(power).max()


def test_damped_slosh_energy_never_increases_and_decays_at_the_damper_rate():
    """ṁ = 0, torque-free, ζ = 0.1: E never increases, and dE/dt = −Σ c σ̇², c = 2ζ m ω_n."""
    f_n, zeta = 0.3, 0.1
    sim = Simulator(_stack({'mass_fraction': 0.3, 'frequency_hz': f_n, 'damping_ratio': zeta,
                            'axes': ['y', 'z']}, omega=(0.01, -0.02, 0.03)))
    sim.set_state(slosh=(0.02, -0.01, 0.0, 0.0))
    dt = 0.01
    tr = sim.advance(30.0, dt)
    energy = _energy(tr)
    assert np.diff(energy).max() <= 1e-12 * energy[0]
    c = 2.0 * zeta * 0.3 * FUEL_R * 2.0 * np.pi * f_n
    loss = -c * np.sum(tr.slosh[2:-2, 2:] ** 2, axis=1)
    assert np.abs(_rate(energy, dt) - loss).max() <= 1e-6 * np.abs(loss).max()
    assert energy[0] - energy[-1] > 0.5 * tr.potential_energy[0]  # the swing died out


def _prolate(slosh):
    tanks = [{'name': 'd', 'body': 'a', 'position': [-3.0, 0, 0], 'capacity': 500.0,
              'fuel': 300.0},
             {'name': 'r', 'body': 'a', 'position': [3.0, 0, 0], 'capacity': 500.0,
              'fuel': 300.0}]
    for t in tanks if slosh else ():
        t['slosh'] = slosh
    return scenario_from_dict({
        'version': 1, 'name': 'prolate',
        'bodies': [{'name': 'a', 'mass': 400.0, 'position': [0.0, 0, 0],
                    'shape': {'type': 'cylinder', 'radius': 0.8, 'length': 8.0, 'axis': 'x'}}],
        'tanks': tanks, 'transfer': {'from': 'd', 'to': 'r', 'rate': 0.0, 'max_rate': 1.0},
        'attitude': {'frame': 'eci', 'angular_velocity': [0.5, 0.005, 0.0]}})


def _nutation_deg(tr):
    """Angle between the total momentum and the body's spin (x) axis."""
    body = np.array([quat_to_matrix(q).T @ h for q, h in zip(tr.quaternion,
                                                             tr.angular_momentum)])
    return np.degrees(np.arccos(np.abs(body[:, 0]) / np.linalg.norm(body, axis=1)))


def test_major_axis_rule_damped_slosh_grows_the_nutation_of_a_minor_axis_spin():
    """A prolate stack (I_x = 128, I_t = 7597 kg·m²) spinning about x: with damped slosh the
    nutation angle grows once the slosh has settled (energy leaves at constant |H|); without
    slosh it is constant to 1e-7 deg (integrator drift), 10 000 times less than the growth."""
    rigid = _nutation_deg(Simulator(_prolate(None)).advance(300.0, 2.0))
    assert np.ptp(rigid) <= 1e-7
    sim = Simulator(_prolate({'mass_fraction': 0.5, 'frequency_hz': 0.1,
                              'damping_ratio': 0.2, 'axes': ['y', 'z']}))
    tr = sim.advance(300.0, 2.0)
    nutation = _nutation_deg(tr)
    settled = nutation[75:]  # after 150 s: the start-up transient has died out
    assert np.all(np.diff(settled) > 0.0)
    assert settled[-1] - settled[0] > 5e-4
    h = np.linalg.norm(tr.angular_momentum, axis=1)
    assert np.abs(h / h[0] - 1.0).max() <= 1e-9


def test_empty_tank_slosh_is_massless_and_fills_with_the_flow():
    """centaur_10_slosh starts with the receiver empty: its slosh mass is 0 (no singular
    matrix), grows as 20 % of the fuel, and the run conserves H with the environment off."""
    import yaml
    data = yaml.safe_load(open(load_scenario('centaur_10_slosh').source))
    data.pop('orbit')
    data['environment'] = {}
    data['attitude'] = {'frame': 'eci', 'angular_velocity': [0.001, 0.01, 0.005]}
    sim = Simulator(scenario_from_dict(data))
    assert sim.slosh.mass(0.0)[1] == 0.0
    tr = sim.advance(200.0, 10.0)
    h = tr.angular_momentum
    assert np.linalg.norm(h - h[0], axis=1).max() <= 1e-9 * np.linalg.norm(h[0])
    assert sim.slosh.mass(tr.transferred[-1])[1] == pytest.approx(0.2 * 2000.0)


def test_slosh_outputs_are_labelled_per_tank_and_axis():
    sim = Simulator(load_scenario('centaur_10_slosh'))
    assert sim.slosh_labels == (
        'donor.y.displacement_m', 'donor.z.displacement_m', 'receiver.y.displacement_m',
        'receiver.z.displacement_m', 'donor.y.rate_m_s', 'donor.z.rate_m_s',
        'receiver.y.rate_m_s', 'receiver.z.rate_m_s')
    assert len(sim.sample().slosh) == 8
    assert SLOSH == 'refuel/slosh'


@pytest.mark.parametrize('slosh, problem', [
    ({'mass_fraction': 0.0, 'frequency_hz': 0.1}, 'mass_fraction'),
    ({'mass_fraction': 0.3, 'frequency_hz': -1.0}, 'frequency_hz'),
    ({'mass_fraction': 0.3, 'frequency_hz': 1e9}, 'frequency_hz'),
    ({'mass_fraction': 0.3, 'frequency_hz': 0.1, 'axes': ['y', [0, 1, 1]]}, 'perpendicular'),
    ({'mass_fraction': 0.3, 'frequency_hz': 0.1, 'axes': []}, 'axes'),
    ({'mass_fraction': 0.3, 'frequency_hz': 0.1, 'axes': ['w']}, 'axes'),
    ({'mass_fraction': 0.3, 'frequency_hz': 0.1, 'axes': [[0, 0, 0]]}, 'zero'),
    ({'mass_fraction': float('nan'), 'frequency_hz': 0.1}, 'finite'),
    ({'mass_fraction': 0.3, 'frequency_hz': 0.1, 'wobble': 1}, 'unknown key'),
])
def test_bad_slosh_blocks_are_rejected_with_the_key(slosh, problem):
    with pytest.raises(ScenarioError, match=problem):
        _stack(slosh)


def test_a_slosh_mass_that_leaves_its_tank_stops_the_run_with_the_reason():
    """A 1e-4 Hz slosh mass on a tumbling stack is flung out: the run stops once it is past
    its tank (the host box's half diagonal here), naming the tank; nothing silent."""
    from refuel_ros.errors import SimulationError
    sim = Simulator(_stack({'mass_fraction': 0.3, 'frequency_hz': 1e-4, 'axes': ['y', 'z']},
                           omega=(0.0, 0.05, 0.3)))
    reach = sim.slosh.masses[0].reach
    assert reach == pytest.approx(0.5 * np.sqrt(3 * B_EDGE ** 2))
    with pytest.raises(SimulationError, match="slosh mass of tank 'receiver'.*out of the tank"):
        sim.advance(3000.0, 10.0)
    s, _ = sim.slosh.displacements(sim.slosh_state)
    assert np.linalg.norm(s[0]) <= reach  # the last good state is kept


@pytest.mark.process
def test_fixed_steps_too_long_for_the_slosh_mode_are_named(tmp_path):
    """refuel simulate --step warns with the steps per period (sim_node does at start)."""
    import subprocess
    import sys
    path = tmp_path / 'fast.yaml'
    path.write_text(yaml.safe_dump(yaml.safe_load(_stack(
        {'mass_fraction': 0.3, 'frequency_hz': 10.0, 'axes': ['y']}).text)))
    proc = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', str(path),
                           '--duration', '1', '--step', '0.01'], capture_output=True,
                          text=True, timeout=120)
    assert 'slosh at 10 Hz gets 10.0 steps per period' in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_duplicate_panel_names_and_tiny_ramps_are_rejected():
    import yaml as _yaml
    from refuel_ros.scenario import scenario_from_dict as load
    data = _yaml.safe_load(_stack(None).text)
    data['tanks'][1].pop('slosh')
    panel = {'name': 'wing', 'size': [1.0, 1.0], 'normal': [0, 0, 1], 'position': [2, 1, 0],
             'mass': 5.0}
    data['bodies'][1]['panels'] = [panel, dict(panel)]
    with pytest.raises(ScenarioError, match="duplicate panel name 'wing'"):
        load(data)
    data['bodies'][1].pop('panels')
    data['transfer']['ramp_s'] = 1e-200
    with pytest.raises(ScenarioError, match='ramp_s: must be 0 .a step. or at least'):
        load(data)
