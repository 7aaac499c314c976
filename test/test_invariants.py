"""The invariants of PHYSICS.md §2 for the torque-free (and controlled) closed stack."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.rotation import euler321_rates, euler321_to_matrix, quat_to_matrix

from helpers import mission, two_tank

RTOL, ATOL = 1e-11, 1e-13  # PHYSICS.md §2 integrator settings


def _general_stack(rate=0.5):
    """A turned third body on the tank axis: I_C has products of inertia and ω all
    components, while the COM stays on the line, so h_rel = 0 and Eq. 3 holds exactly (the
    off-axis cases are test_line_momentum.py's)."""
    arm = {'name': 'arm', 'mass': 200.0, 'shape': {'type': 'box', 'size': [0.4, 1.6, 0.2]},
           'position': [0.3, 0.0, 0.0], 'orientation': {'euler_321_deg': [10.0, 20.0, 30.0]}}
    return two_tank(rate=rate, amount=200.0, omega=(0.02, -0.01, 0.015), extra_bodies=[arm],
                    euler_deg=(10.0, -20.0, 30.0))


def test_mass_is_conserved_and_tanks_stay_within_limits():
    """Check 1: m1 + m2 = M to 1e-12 relative; m_k >= 0; transfer stops at T."""
    sim = Simulator(two_tank(rate=2.0, capacity=2000.0))  # receiver never fills
    tr = sim.advance(600.0, 1.0, rtol=RTOL, atol=ATOL)
    total = tr.fuel.sum(axis=1) + 1.0
    assert np.abs(total / tr.mass - 1.0).max() <= 1e-12
    assert tr.fuel.min() >= 0.0
    assert tr.fuel[-1, 0] == 0.0  # donor emptied exactly, no overshoot
    assert sim.events == [(400.0, 'donor empty')]


def test_inertial_momentum_conserved_torque_free():
    """Check 4: R_NB I_C ω is a constant vector, 1e-9 relative (general inertia tensor)."""
    tr = Simulator(_general_stack()).advance(500.0, 5.0, rtol=RTOL, atol=ATOL)
    h = tr.angular_momentum
    assert np.abs(tr.inertia[:, 0, 1]).max() > 1.0  # products of inertia present
    drift = np.linalg.norm(h - h[0], axis=1).max() / np.linalg.norm(h[0])
    assert drift <= 1e-9


def test_body_frame_momentum_magnitude_constant():
    """Check 5: |I_C ω| constant, 1e-9 relative."""
    tr = Simulator(_general_stack()).advance(500.0, 5.0, rtol=RTOL, atol=ATOL)
    mag = np.linalg.norm(np.einsum('nij,nj->ni', tr.inertia, tr.omega), axis=1)
    assert np.abs(mag / mag[0] - 1.0).max() <= 1e-9


def test_energy_rate_identity_with_control_torque():
    """Check 6: dT/dt = ω·τ − ½ ωᵀ İ ω (Eq. 4), 1e-6 relative with a numerical dT/dt."""
    sim = Simulator(_general_stack())
    sim.set_control_torque((0.3, -0.2, 0.5))
    dt = 0.01
    tr = sim.advance(20.0, dt, rtol=RTOL, atol=ATOL)
    energy = tr.rotational_energy
    numeric = (energy[2:] - energy[:-2]) / (2 * dt)
    w = tr.omega[1:-1]
    idot = -tr.torques['mass_flow'][1:-1]  # = İ ω
    formula = np.einsum('ni,ni->n', w, tr.torques['control'][1:-1]) \
        - 0.5 * np.einsum('ni,ni->n', w, idot)
    assert np.abs(numeric - formula).max() <= 1e-6 * np.abs(formula).max()
    assert np.abs(0.5 * np.einsum('ni,ni->n', w, idot)).max() > 1e-3 * np.abs(formula).max()


def test_single_axis_closed_form_rate_and_angle():
    """Check 7: ω_z = H / I_t(t) and θ_z(t) of PHYSICS.md §1.9, 1e-10 relative."""
    mdot = 1.0
    sim = Simulator(two_tank(rate=mdot, omega=(0.0, 0.0, 0.01), amount=300.0))
    tr = sim.advance(300.0, 1.0, rtol=RTOL, atol=ATOL)
    ti = sim.transfer_inertia
    a, b, c = ti.c0[2, 2], mdot * ti.c1[2, 2], -mdot ** 2 * ti.c2[2, 2]
    t = tr.t
    big_h = a * 0.01
    np.testing.assert_allclose(tr.omega[:, 2], big_h / (a + b * t - c * t * t), rtol=1e-10)
    sq = math.sqrt(b * b + 4 * a * c)
    theta = big_h / sq * (np.log((sq + 2 * c * t - b) / (sq - 2 * c * t + b))
                          - math.log((sq - b) / (sq + b)))
    q = tr.quaternion
    simulated = np.unwrap(2.0 * np.arctan2(q[:, 3], q[:, 0]))
    np.testing.assert_allclose(simulated[1:], theta[1:], rtol=1e-10)
    assert np.abs(tr.omega[:, :2]).max() == 0.0


@pytest.mark.parametrize('mdot', [0.25, 1.0, 4.0])
def test_final_rate_ratio_independent_of_flow_rate(mdot):
    """Check 8: torque-free ω(T)/ω(0) = I(0)/I(T) for any ṁ, 1e-9."""
    sim = Simulator(two_tank(rate=mdot, amount=300.0))
    tr = sim.advance(300.0 / mdot, 300.0 / mdot, rtol=RTOL, atol=ATOL)
    ratio = tr.omega[-1, 1] / tr.omega[0, 1]
    expected = tr.inertia[0, 1, 1] / tr.inertia[-1, 1, 1]
    assert ratio == pytest.approx(expected, rel=1e-9)
    assert ratio == pytest.approx(2562.438561438562 / 4001.0000000000005, rel=1e-9)


def test_rigid_body_nutation_when_no_flow():
    """Check 9: ṁ = 0, axisymmetric: ω_x constant, transverse ω turns at λ = (I_a−I_t)ω_a/I_t."""
    sim = Simulator(two_tank(rate=0.0, omega=(0.05, 0.01, 0.0)))
    tr = sim.advance(200.0, 2.0, rtol=RTOL, atol=ATOL)
    i_a, i_t = tr.inertia[0, 0, 0], tr.inertia[0, 1, 1]
    lam = (i_a - i_t) * 0.05 / i_t
    np.testing.assert_allclose(tr.omega[:, 0], 0.05, rtol=1e-12)
    np.testing.assert_allclose(tr.omega[:, 1], 0.01 * np.cos(lam * tr.t), rtol=0, atol=1e-11)
    np.testing.assert_allclose(tr.omega[:, 2], 0.01 * np.sin(lam * tr.t), rtol=0, atol=1e-11)


@pytest.mark.parametrize('donor, receiver, spins_up', [(800.0, 200.0, False),
                                                       (200.0, 800.0, True)])
def test_damping_sign_follows_inertia_change(donor, receiver, spins_up):
    """Check 10: heavy -> light raises I and lowers |ω_t|; light -> heavy spins up."""
    tr = Simulator(two_tank(donor, receiver, rate=1.0, amount=100.0)).advance(
        100.0, 10.0, rtol=RTOL, atol=ATOL)
    d_inertia = np.diff(tr.inertia[:, 1, 1])
    d_rate = np.diff(np.abs(tr.omega[:, 1]))
    if spins_up:
        assert (d_inertia < 0).all() and (d_rate > 0).all()
    else:
        assert (d_inertia > 0).all() and (d_rate < 0).all()


def test_centaur_inertia_peaks_when_masses_cross():
    """Check 10 on the mission case: I_t rises, peaks mid-transfer, then falls (partial
    spin-up); |ω| has its minimum at the same sample."""
    sim = Simulator(mission('centaur_10'))  # torque-free: environment off
    tr = sim.advance(1680.0, 10.0, rtol=RTOL, atol=ATOL)
    i_t = tr.inertia[:, 1, 1]
    k = int(np.argmax(i_t))
    assert 0.2 * len(tr) < k < 0.9 * len(tr)
    assert i_t[k] > 1.05 * i_t[-1] and i_t[-1] > i_t[0]
    assert int(np.argmin(np.linalg.norm(tr.omega, axis=1))) == k


def test_quaternion_matches_integrated_euler_angles():
    """Check 11: same R_NB from the quaternion and from 3-2-1 kinematics; |q| = 1; 1e-10."""
    w_a, w_t = 0.05, 0.01
    sim = Simulator(two_tank(rate=0.0, omega=(w_a, w_t, 0.0), euler_deg=(5.0, 10.0, -15.0)))
    tr = sim.advance(60.0, 1.0, rtol=RTOL, atol=ATOL)
    i_a, i_t = tr.inertia[0, 0, 0], tr.inertia[0, 1, 1]
    lam = (i_a - i_t) * w_a / i_t

    def omega(t):  # analytic torque-free rates (check 9)
        return np.array([w_a, w_t * np.cos(lam * t), w_t * np.sin(lam * t)])

    angles0 = np.radians([5.0, 10.0, -15.0])
    sol = solve_ivp(lambda t, e: euler321_rates(e, omega(t)), (0, 60), angles0,
                    t_eval=tr.t, rtol=1e-12, atol=1e-14, method='DOP853')
    for k, t in enumerate(tr.t):
        expected = euler321_to_matrix(*sol.y[:, k])
        assert np.abs(quat_to_matrix(tr.quaternion[k]) - expected).max() <= 1e-10
    np.testing.assert_allclose(np.linalg.norm(tr.quaternion, axis=1), 1.0, rtol=0, atol=1e-15)


def test_flow_stops_at_event_and_rate_is_continuous():
    """Check 12: the stop is located exactly; ω is continuous across it and the fixed-step
    RK4 that straddles the event agrees with the adaptive run."""
    sc = two_tank(rate=1.0, amount=123.456)
    adaptive = Simulator(sc)
    tr = adaptive.advance(130.0, 0.5, rtol=RTOL, atol=ATOL)
    assert adaptive.events == [(pytest.approx(123.456, abs=1e-12), 'amount transferred')]
    assert tr.transferred[-1] == 123.456
    fixed = Simulator(sc)
    fixed.run_fixed(130.0, 0.1, 0.1)  # 123.456 s falls inside a step
    assert fixed.transferred == 123.456
    assert fixed.events[0][0] == pytest.approx(123.456, abs=1e-9)
    np.testing.assert_allclose(fixed.omega, adaptive.omega, rtol=1e-9, atol=1e-15)


def test_time_reversal_returns_initial_state():
    """Check 13: run forward, then reverse ṁ and ω: the initial state returns, 1e-8."""
    sim = Simulator(two_tank(rate=1.0, amount=150.0, min_rate=-1.0, omega=(0.01, 0.02, -0.01)))
    q0, w0 = sim.quaternion, sim.omega
    sim.advance(150.0, 150.0, rtol=RTOL, atol=ATOL)
    sim.set_state(omega=-sim.omega)
    sim.set_flow_rate(-1.0)
    sim.advance(150.0, 150.0, rtol=RTOL, atol=ATOL)
    assert sim.transferred == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(-sim.omega, w0, rtol=0, atol=1e-8 * np.linalg.norm(w0))
    np.testing.assert_allclose(quat_to_matrix(sim.quaternion), quat_to_matrix(q0), atol=1e-8)


def test_fixed_step_rk4_matches_closed_form_on_benchmark_case():
    """The node's RK4 at dt = 0.01 s on the PHYSICS.md §6.1 case: ω_y(300) = 0.00640450."""
    sim = Simulator(two_tank(rate=1.0, amount=300.0))
    sim.run_fixed(300.0, 0.01, 300.0)
    assert sim.omega[1] == pytest.approx(0.01 * 2562.438561438562 / 4001.0000000000005,
                                         rel=1e-10)
    assert np.linalg.norm(sim.quaternion) == pytest.approx(1.0, abs=1e-15)


def test_control_torque_changes_rate_as_inverse_inertia_predicts():
    sim = Simulator(two_tank(rate=0.0, omega=(0.0, 0.0, 0.0)))
    tau = np.array([0.0, 2.0, 0.0])
    sim.set_control_torque(tau)
    sim.run_fixed(1.0, 0.01, 1.0)
    inertia = np.array(sim.sample().inertia)
    np.testing.assert_allclose(sim.omega, np.linalg.solve(inertia, tau) * 1.0, rtol=1e-9,
                               atol=1e-15)
