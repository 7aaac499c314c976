"""Checks of the whole scenario once every section is read: the inertia it gives and the
wheels' share of it."""
import numpy as np

from ..dynamics.stack import mass_model, transfer_bounds
from ..errors import ScenarioError


def check_inertia(scenario, source):
    """Reject mass distributions whose inertia about the COM is singular at any fill."""
    model = mass_model(scenario)
    low, high = transfer_bounds(scenario)
    fuel0 = np.array([t.fuel for t in scenario.tanks])
    i, j = scenario.tank_index(scenario.transfer.source), scenario.tank_index(
        scenario.transfer.target)
    for x in (low, 0.0, high):
        fuel = fuel0.copy()
        fuel[i] -= x
        fuel[j] += x
        inertia = model.properties(fuel).inertia
        moments = np.linalg.eigvalsh(inertia)
        check_wheels(scenario, inertia, x, source)
        if moments[0] <= 1e-9 * moments[-1]:
            raise ScenarioError(
                f'{source}: bodies: the inertia about the centre of mass is singular '
                f'(principal moments {np.round(moments, 6).tolist()} kg·m² with {x:g} kg moved): '
                'all mass lies on one line; give the bodies a box or cylinder shape')


def check_parts(scenario, source):
    """Parts that do not yet go together. Hinged panels and slosh masses both move the COM,
    and parts couple only through ω̇ (dynamics/parts.py): their translation through the COM
    would be missed. The panels' İ assumes a constant mass, which a burn breaks."""
    hinged = [f'{b.name}.{p.name}' for b in scenario.bodies for p in b.panels if p.hinge]
    if not hinged:
        return
    if any(t.slosh is not None for t in scenario.tanks):
        raise ScenarioError(f'{source}: bodies: hinged panels ({", ".join(hinged)}) with slosh '
                            'masses in one scenario are not supported yet')
    if scenario.rcs:
        raise ScenarioError(f'{source}: bodies: hinged panels ({", ".join(hinged)}) with RCS '
                            'thrusters (actuators.thrusters) are not supported yet')


def check_wheels(scenario, inertia, x, source):
    """The wheels' spin inertia is part of the bodies' inertia: I_C − Σ J e eᵀ (the stack
    with its wheels' rotors free) must stay positive definite."""
    if not scenario.wheels:
        return
    reduced = inertia - sum(w.inertia * np.outer(w.axis, w.axis) for w in scenario.wheels)
    moments = np.linalg.eigvalsh(reduced)
    if moments[0] <= 1e-9 * np.linalg.eigvalsh(inertia)[-1]:
        raise ScenarioError(
            f'{source}: actuators.reaction_wheels: the wheels\' spin inertia is part of the '
            'bodies\' inertia, and it exceeds it (the stack without its rotors would have '
            f'principal moments {np.round(moments, 6).tolist()} kg·m² with {x:g} kg moved); '
            'lower the wheel inertia')
