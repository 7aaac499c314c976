"""The transfer line's momentum h_rel = ṁ ∫ (r − c) × dr (issue 10, docs/physics.md §Line).

Oracles: the planar closed form ω_z(t) = (I_zz(0) ω_z(0) + h_z(0) − h_z(t)) / I_zz(t), with I_zz
and h_z computed here by hand from the parts (not by the simulator's mass model), and the
conservation of the system's total momentum R (I_C ω + h) under steps, ramps and commands.
"""
import math

import numpy as np
import pytest

from refuel_ros.simulation import Simulator
from refuel_ros.scenario import load_scenario, scenario_from_dict

M_A, M_B, M_D, M_R, LINE_MASS = 300.0, 200.0, 800.0, 200.0, 6.0
A_SIZE, B_SIZE = 2.0, 1.5
P_D, P_R = (-2.0, 0.0, 0.0), (2.0, 0.0, 0.0)
WAYPOINTS = ((-2.0, 1.5, 0.0), (0.5, 1.5, 0.0), (2.0, 0.5, 0.0))  # in the x-y plane


def _scenario(rate=2.0, ramp=0.0, omega=(0.0, 0.0, 0.02), line=WAYPOINTS, slosh=None,
              line_mass=LINE_MASS):
    tanks = [{'name': 'donor', 'body': 'a', 'position': list(P_D), 'capacity': 1000.0,
              'fuel': M_D},
             {'name': 'receiver', 'body': 'b', 'position': list(P_R), 'capacity': 1000.0,
              'fuel': M_R}]
    if slosh:
        for t in tanks:
            t['slosh'] = slosh
    return scenario_from_dict({
        'version': 1, 'name': 'line_test',
        'bodies': [{'name': 'a', 'mass': M_A, 'shape': {'type': 'box', 'size': [A_SIZE] * 3},
                    'position': [-2.0, 0.0, 0.0]},
                   {'name': 'b', 'mass': M_B, 'shape': {'type': 'box', 'size': [B_SIZE] * 3},
                    'position': [2.0, 0.0, 0.0]}],
        'tanks': tanks,
        'transfer': {'from': 'donor', 'to': 'receiver', 'rate': rate, 'max_rate': 10.0,
                     'min_rate': -10.0, 'amount': 500.0, 'line': [list(p) for p in line],
                     'line_mass': line_mass, 'ramp_s': ramp},
        'attitude': {'frame': 'eci', 'angular_velocity': list(omega)}})


def _path():
    return np.array((P_D,) + WAYPOINTS + (P_R,))


def _hand_izz_and_com(x):
    """I_zz (kg·m²) about the COM and the COM (x, y) after x kg moved, from the parts."""
    parts = [(M_A, (-2.0, 0.0), M_A * A_SIZE ** 2 / 6.0),
             (M_B, (2.0, 0.0), M_B * B_SIZE ** 2 / 6.0),
             (M_D - x, P_D[:2], 0.0), (M_R + x, P_R[:2], 0.0)]
    path = _path()
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    for a, b, length in zip(path[:-1], path[1:], lengths):
        m = LINE_MASS * length / lengths.sum()
        # thin rod about z through its middle: m L²/12 times the in-plane part (all in x-y)
        parts.append((m, tuple(0.5 * (a[:2] + b[:2])), m * length ** 2 / 12.0))
    total = sum(m for m, _, _ in parts)
    cx = sum(m * p[0] for m, p, _ in parts) / total
    cy = sum(m * p[1] for m, p, _ in parts) / total
    izz = sum(j + m * ((p[0] - cx) ** 2 + (p[1] - cy) ** 2) for m, p, j in parts)
    return izz, np.array([cx, cy, 0.0])


def _hand_hz(mdot, com):
    """ṁ ∫ (r − c) × dr along the path, z component, by the trapezoid rule on fine points
    (exact: the integrand is linear along each segment)."""
    total = 0.0
    path = _path()
    for a, b in zip(path[:-1], path[1:]):
        s = np.linspace(0.0, 1.0, 201)
        r = a + np.outer(s, b - a)
        integrand = np.cross(r - com, b - a)[:, 2]
        total += np.trapezoid(integrand, s)
    return mdot * total


@pytest.mark.parametrize('ramp', [0.0, 20.0])
def test_planar_rate_matches_closed_form_with_line_momentum(ramp):
    """ω_z(t) = (I_zz(0) ω_z(0) + h_z(0) − h_z(t)) / I_zz(t): constant ṁ, a ramp, and a
    step command (an impulse) mid-run; 1e-9 relative."""
    sim = Simulator(_scenario(ramp=ramp))
    assert sim.line is not None
    w0 = 0.02
    i0, c0 = _hand_izz_and_com(0.0)
    h0 = _hand_hz(sim.flow_rate, c0)
    first = sim.advance(60.0, 5.0)
    sim.set_flow_rate(-1.0)
    second = sim.advance(60.0, 5.0)
    worst = 0.0
    for tr in (first, second):
        for k in range(len(tr)):
            izz, com = _hand_izz_and_com(tr.transferred[k])
            expected = (i0 * w0 + h0 - _hand_hz(tr.flow_rate[k], com)) / izz
            worst = max(worst, abs(tr.omega[k, 2] / expected - 1.0))
            assert abs(tr.omega[k, 0]) + abs(tr.omega[k, 1]) < 1e-15
    assert worst <= 1e-9
    # the line's momentum is really there: after the step, ω is far from the collinear I(0)/I
    izz, com = _hand_izz_and_com(second.transferred[-1])
    assert abs(second.omega[-1, 2] / (i0 * w0 / izz) - 1.0) > 0.05


def _total_momentum_drift(run):
    h = np.concatenate([part.angular_momentum for part in run])
    return np.linalg.norm(h - h[0], axis=1).max() / np.linalg.norm(h[0])


def _commanded(sim, advance):
    """A run with the initial flow, a reversal, a stop and a restart."""
    parts = [advance(sim, 20.0)]
    for rate in (-3.0, 0.0, 5.0):
        sim.set_flow_rate(rate)
        parts.append(advance(sim, 20.0))
    return parts


SLOSH = {'mass_fraction': 0.3, 'frequency_hz': 0.2, 'damping_ratio': 0.0, 'axes': ['y', 'z']}


@pytest.mark.parametrize('ramp', [0.0, 4.0])
@pytest.mark.parametrize('slosh', [None, SLOSH])
@pytest.mark.parametrize('integrator', ['adaptive', 'rk4'])
def test_total_momentum_constant_torque_free_with_every_effect(ramp, slosh, integrator):
    """Off-axis line, steps or ramps, commanded flow, undamped slosh, 3-axis tumble:
    refuel/angular_momentum stays constant to 1e-9 relative, adaptive and RK4 at 0.01 s."""
    sim = Simulator(_scenario(ramp=ramp, omega=(0.01, -0.02, 0.03), slosh=slosh))

    def advance(s, duration):
        if integrator == 'adaptive':
            return s.advance(duration, 1.0)
        return s.run_fixed(duration, 0.01, 0.5)
    parts = _commanded(sim, advance)
    assert _total_momentum_drift(parts) <= 1e-9
    if slosh:
        assert np.abs(parts[-1].slosh).max() > 1e-5  # the slosh masses did move
    # without h_rel the rigid part alone is far from constant: the test has teeth
    rigid = np.concatenate([np.einsum('nij,nj->ni', p.inertia, p.omega) for p in parts])
    mag = np.linalg.norm(rigid, axis=1)
    assert np.abs(mag / mag[0] - 1.0).max() > 1e-3


def test_step_command_is_an_impulse_that_keeps_total_momentum():
    """With ramp_s = 0 a command steps ṁ: ω jumps at once by −I⁻¹ Δh, the attitude does not."""
    sim = Simulator(_scenario(rate=0.0, omega=(0.0, 0.0, 0.0)))
    before = sim.sample()
    sim.set_flow_rate(4.0)
    after = sim.sample()
    assert after.quaternion == before.quaternion
    assert np.allclose(after.angular_momentum, before.angular_momentum, atol=1e-12)
    izz, com = _hand_izz_and_com(0.0)
    assert after.omega[2] == pytest.approx(-_hand_hz(4.0, com) / izz, rel=1e-12)
    assert after.line_momentum[2] == pytest.approx(_hand_hz(4.0, com), rel=1e-12)


def test_ramp_moves_the_flow_linearly_and_x_exactly():
    """ṁ goes linearly from the current value to the command over ramp_s; x follows the
    integral of that ramp exactly (closed form ½ ṁ t² / ramp)."""
    sim = Simulator(_scenario(rate=0.0, ramp=10.0, omega=(0.0, 0.0, 0.0)))
    sim.set_flow_rate(4.0)
    tr = sim.run_fixed(15.0, 0.01, 0.5)
    t = tr.t
    expected_rate = np.minimum(t / 10.0, 1.0) * 4.0
    expected_x = np.where(t < 10.0, 0.5 * 4.0 * t ** 2 / 10.0, 20.0 + 4.0 * (t - 10.0))
    assert np.abs(tr.flow_rate - expected_rate).max() <= 1e-12
    assert np.abs(tr.transferred - expected_x).max() <= 1e-9


def test_flow_limit_during_a_ramp_is_located_and_stops_with_an_impulse():
    """x + ṁ τ + ½ m̈ τ² reaches the amount: the event time solves the quadratic, x lands
    exactly on it, and the stop keeps total momentum."""
    sim = Simulator(_scenario(rate=0.0, ramp=50.0, omega=(0.0, 0.0, 0.01)))
    sim.set_flow_rate(10.0)  # 500 kg: reached at t = sqrt(2·500·50/10) = 70.71 s (ramp 50 s)
    h0 = np.array(sim.sample().angular_momentum)
    tr = sim.advance(100.0, 1.0)
    ramp_x = 0.5 * 10.0 * 50.0
    t_hit = 50.0 + (500.0 - ramp_x) / 10.0
    assert sim.events == [(pytest.approx(t_hit, abs=1e-9), 'amount transferred')]
    assert tr.transferred[-1] == 500.0
    assert np.linalg.norm(tr.angular_momentum - h0, axis=1).max() <= 1e-9 * np.linalg.norm(h0)
    # and inside the ramp (a bound hit while m̈ ≠ 0): 2·100 kg amount
    sim = Simulator(_scenario(rate=0.0, ramp=100.0, omega=(0.0, 0.0, 0.01)))
    sim.set_flow_rate(10.0)
    sim.run_fixed(120.0, 0.01, 1.0)
    assert sim.events[0][0] == pytest.approx(100.0, abs=1e-9)  # ½·0.1·t² = 500 at t = 100


def test_collinear_missions_keep_the_thesis_equations_bit_for_bit():
    """The shipped thesis missions are collinear: h_rel ≡ 0 exactly, no effector is built,
    and the rigid equations run unchanged (their numbers are pinned in test_mass_properties
    and test_invariants)."""
    for name in ('oe_astro_nextsat', 'trmm_100', 'trmm_85', 'trmm_70', 'trmm_55',
                 'centaur_0p5', 'centaur_1', 'centaur_2p5', 'centaur_10'):
        sim = Simulator(load_scenario(name))
        assert sim.line is None and sim.slosh is None, name
        assert sim.sample().line_momentum == (0.0, 0.0, 0.0)


def test_offaxis_centaur_line_carries_two_mdot_b_d():
    """centaur_10_offaxis_line: tanks on the axis, the line 1 m off it over D = 11.34 m, so
    h_rel = ṁ ∫ (r − c) × dr = −ṁ D (2 b − c_y) ẑ: the two radial legs and the run give −2 b D,
    and the line's own 150 kg lift the COM by c_y."""
    sim = Simulator(load_scenario('centaur_10_offaxis_line'))
    h = sim.sample().line_momentum
    lengths, heights = (1.0, 11.34, 1.0), (0.5, 1.0, 0.5)
    c_y = 150.0 * sum(a * y for a, y in zip(lengths, heights)) / sum(lengths) / (
        2247.0 + 2100.0 + 20830.0 + 150.0)
    assert h[2] == pytest.approx(-10.0 * 11.34 * (2.0 * 1.0 - c_y), rel=1e-12)
    assert math.hypot(h[0], h[1]) < 1e-9


@pytest.mark.parametrize('transfer, problem', [
    ({'line': [[0, 1e9, 0]]}, r'line\.0\.1'), ({'line': 'up'}, 'waypoints'),
    ({'line': [[0, 1]]}, '3 numbers'), ({'line_mass': -1.0}, 'line_mass'),
    ({'line_mass': float('nan')}, 'finite'), ({'ramp_s': -2.0}, 'ramp_s'),
    ({'ramp_s': 1e300}, 'ramp_s'), ({'line': [[0, 1, 0]] * 65}, 'at most 64'),
])
def test_bad_line_and_ramp_keys_are_rejected_with_the_key(transfer, problem):
    from refuel_ros.scenario import ScenarioError
    import yaml
    data = yaml.safe_load(_scenario().text)
    data['transfer'].update(transfer)
    with pytest.raises(ScenarioError, match=problem):
        scenario_from_dict(data)


def test_energy_rate_with_the_line_loses_the_work_of_its_momentum_rate():
    """From I ω̇ = τ − İ ω − ω × (I ω + h) − ḣ: d(½ ωᵀ I ω)/dt = ω·τ − ½ ωᵀ İ ω − ω·ḣ (the
    gyroscopic term does no work). Checked with five-point differences of the published
    rotational energy and line momentum, during a ramp (m̈ ≠ 0) with a control torque on."""
    torque = np.array([0.4, -0.3, 0.2])
    sim = Simulator(_scenario(rate=0.0, ramp=20.0, omega=(0.01, -0.02, 0.03)))
    sim.set_flow_rate(6.0)
    sim.set_control_torque(torque)
    dt = 0.01
    tr = sim.advance(15.0, dt)

    def rate(y):
        return (-y[4:] + 8.0 * y[3:-1] - 8.0 * y[1:-3] + y[:-4]) / (12.0 * dt)
    w = tr.omega[2:-2]
    idot_w = -tr.torques['mass_flow'][2:-2]  # İ ω
    h_dot = rate(tr.line_momentum)
    expected = w @ torque - 0.5 * np.einsum('ni,ni->n', w, idot_w) - np.einsum(
        'ni,ni->n', w, h_dot)
    numeric = rate(tr.rotational_energy)
    assert np.abs(numeric - expected).max() <= 1e-6 * np.abs(expected).max()
    assert np.abs(np.einsum('ni,ni->n', w, h_dot)).max() > 1e-3 * np.abs(expected).max()
