"""Numerics the user relies on (issue 10 §6): chunking, step stamps, coinciding limits, ends."""
import dataclasses

import numpy as np
import pytest

from refuel_ros.runs import run_simulation
from refuel_ros.simulation import Simulator
from refuel_ros.simulation import ATOL, RTOL
from refuel_ros.messages import stamp_ns
from refuel_ros.scenario import builtin_names, load_scenario

from helpers import two_tank


def _torque_free(name, omega=(0.01, 0.02, -0.015)):
    sc = load_scenario(name)
    return dataclasses.replace(
        sc, orbit=None, environment=type(sc.environment)(), thrusters=(),
        attitude=dataclasses.replace(sc.attitude, frame='eci', rate_frame='eci',
                                     angular_velocity=omega))


THESIS = [n for n in builtin_names() if not n.endswith(('_line', '_slosh', '_arrays'))]


@pytest.mark.parametrize('name', THESIS)
def test_one_advance_over_the_full_transfer_keeps_momentum_to_1e_10(name):
    """Default tolerances, one advance call over the whole transfer (3-axis tumble)."""
    sim = Simulator(_torque_free(name))
    duration = 1.05 * sim.limits.high / sim.scenario.transfer.rate
    tr = sim.advance(duration, duration / 2)
    h = tr.angular_momentum
    assert np.linalg.norm(h - h[0], axis=1).max() <= 1e-10 * np.linalg.norm(h[0])
    assert (RTOL, ATOL) == (1e-11, 1e-14)


@pytest.mark.parametrize('name', ['oe_astro_nextsat', 'centaur_2p5', 'centaur_10_offaxis_line'])
def test_adaptive_result_does_not_depend_on_the_output_rate_or_progress(name):
    """The CLI's run (100 samples, progress told as it goes) is one advance: it ends in the
    same state, bit for bit, as one advance sampled only at its ends (the samples are the
    solver's dense output, not restarts), and progress rises to the total."""
    one = Simulator(_torque_free(name))
    duration = 1.05 * one.limits.high / one.scenario.transfer.rate
    whole = one.advance(duration, duration)
    told = []
    sampled = run_simulation(Simulator(_torque_free(name)), duration, 100.0 / duration, None,
                             RTOL, lambda done, total: told.append((done, total)))
    assert sampled.t[-1] == whole.t[-1] and len(sampled) == 101
    assert np.array_equal(sampled.omega[-1], whole.omega[-1])
    assert np.array_equal(sampled.quaternion[-1], whole.quaternion[-1])
    assert told[-1] == (100, 100) and [d for d, _ in told] == sorted(d for d, _ in told)


@pytest.mark.parametrize('rate_hz', [3.0, 100.0, 300.0, 997.0])
def test_fixed_step_k_is_stamped_exactly_k_over_rate(rate_hz):
    """t = k·dt, not a running sum: after 20 000 steps the stamp is round(k·1e9/rate) ns."""
    sim = Simulator(two_tank(rate=0.01))
    for k in range(1, 20001):
        sim.step(1.0 / rate_hz)
        if k % 997 == 0 or k == 20000:
            assert stamp_ns(sim.t) == round(k * 1e9 / rate_hz), k
    assert sim.t == 20000 * (1.0 / rate_hz)


def test_coinciding_flow_limits_are_all_named():
    """Donor fuel equal to the amount: the stop names both limits, in both integrators."""
    for run in ('advance', 'fixed'):
        sim = Simulator(two_tank(m_donor=100.0, rate=1.0, amount=100.0, capacity=1000.0))
        if run == 'advance':
            sim.advance(150.0, 10.0)
        else:
            sim.run_fixed(150.0, 0.1, 1.0)
        assert sim.events[-1][1] == 'donor empty and amount transferred'
        assert sim.events[-1][0] == pytest.approx(100.0, abs=1e-9)


@pytest.mark.parametrize('step', [None, 0.01])
def test_duration_between_samples_still_ends_at_the_duration(step):
    """--duration 2.55 at 1 Hz output: samples at 0, 1, 2 and 2.55 s."""
    tr = run_simulation(Simulator(two_tank()), 2.55, 1.0, step, RTOL, lambda d, t: None)
    assert tr.t.tolist() == pytest.approx([0.0, 1.0, 2.0, 2.55], abs=1e-12)
