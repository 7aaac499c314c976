"""The one interface for parts (dynamics/parts.py): a part the simulator has never seen,
added in one line where parts are built, runs through both integrators and the sampler with
no edit of either (issue 19).

The part is a free rotor: a spinning disc on a bearing with no motor and no friction,
written here from its own equations and not from actuators/wheels.py. Oracles, derived here:
nothing outside acts on the stack, so its momentum about the COM is constant in eci while
propellant moves (a closed system); no torque acts on the rotor about its axis, so its
absolute spin J (Ω + e·ω) is constant; with no flow the kinetic energy
½ ωᵀ I_C ω + J Ω (e·ω) + ½ J Ω² is constant too.
"""
import math

import numpy as np
import pytest

from refuel_ros.dynamics.parts import StatePart, Terms
from refuel_ros.dynamics.vec import ZERO, dot, scale
from refuel_ros.errors import SimulationError
from refuel_ros.simulation import Simulator
from refuel_ros.simulation.bounds import out_of_bounds

from test_line_momentum import _scenario

AXIS = (0.6, 0.0, 0.8)
SPIN_INERTIA = 2.0  # kg·m²
SPIN0 = 40.0  # rad/s, relative to the body


class FreeRotor(StatePart):
    """State Ω (rad/s about AXIS, relative to the body). Its row J (Ω̇ + e·ω̇) = 0 and its
    momentum h = J Ω e; reduced to the hub's rows: G B⁻¹ R = J e eᵀ, a = −e·ω̇."""

    name = 'free rotor'
    state_size = 1

    def initial_state(self):
        return (SPIN0,)

    def momentum(self, inst, y):
        return scale(SPIN_INERTIA * y[0], AXIS)

    def terms(self, inst, y):
        e, j = AXIS, SPIN_INERTIA
        shift = (j * e[0] * e[0], j * e[1] * e[1], j * e[2] * e[2],
                 j * e[0] * e[1], j * e[0] * e[2], j * e[1] * e[2])
        return Terms(h=self.momentum(inst, y), hdot0=ZERO, inertia_shift=shift,
                     back=lambda w_dot, _scale, impulse=False: (-dot(AXIS, w_dot),))

    def derivative(self, y, accelerations):
        return tuple(accelerations)

    def jumped(self, y, jumps):
        return (y[0] + jumps[0],)

    def energy(self, inst, y):
        return SPIN_INERTIA * y[0] * dot(AXIS, inst.omega) + 0.5 * SPIN_INERTIA * y[0] ** 2, 0.0

    def labels(self):
        return ('free rotor spin',)


class WithRotor(Simulator):
    def build_parts(self, *args):
        self.rotor = FreeRotor()
        return super().build_parts(*args) + (self.rotor,)  # the one line


def absolute_spin(sim):
    return SPIN_INERTIA * (sim.part_state(sim.rotor)[0] + dot(AXIS, tuple(sim.omega)))


@pytest.mark.parametrize('integrator', ['adaptive', 'fixed'])
def test_a_new_part_keeps_momentum_and_its_own_spin_while_propellant_moves(integrator):
    sim = WithRotor(_scenario(rate=2.0, omega=(0.01, -0.02, 0.03), line_mass=0.0))
    assert sim.parts[-1] is sim.rotor and not sim._fast
    spin0 = absolute_spin(sim)
    if integrator == 'adaptive':
        tr = sim.advance(200.0, 10.0)
    else:
        tr = sim.run_fixed(200.0, 0.01, 10.0)
    assert sim.transferred == pytest.approx(400.0)  # the inertia changed under it
    h = tr.angular_momentum
    drift = np.abs(h - h[0]).max() / np.linalg.norm(h[0])
    assert drift < 1e-8, drift
    assert absolute_spin(sim) == pytest.approx(spin0, rel=1e-9)
    # the rotor's momentum is in H: without it, H would not be what it was at t = 0
    assert np.linalg.norm(h[0]) > 10 * SPIN_INERTIA * SPIN0 * 1e-3


def test_a_new_part_keeps_energy_without_flow():
    sim = WithRotor(_scenario(rate=0.0, omega=(0.01, -0.02, 0.03), line_mass=0.0))
    tr = sim.advance(300.0, 10.0)
    e = tr.kinetic_energy
    rigid = tr.rotational_energy
    assert np.abs(e - e[0]).max() < 1e-9 * e[0]
    assert np.abs(rigid - rigid[0]).max() > 1e3 * np.abs(e - e[0]).max()  # the part moves it


def test_a_new_part_is_named_when_its_state_is_not_finite():
    sim = WithRotor(_scenario(rate=0.0, line_mass=0.0))
    state = sim._state[:-1] + (math.nan,)
    assert out_of_bounds(sim, state) == 'free rotor spin not finite'
    sim._state = state
    with pytest.raises(SimulationError, match='not finite'):  # NaN reaches q in one stage
        sim.step(0.1)
    assert sim.t == 0.0 and sim._state is state  # the state before the step is kept
