"""Checks of the whole scenario once every section is read: the inertia it gives, the
wheels' share of it, and the parts that do not yet go together."""
import math

import numpy as np

from ..dynamics.stack import hinge_modes, mass_model, transfer_bounds
from ..errors import ScenarioError

HINGE_FREQUENCY_MAX = 100.0  # Hz on the free stack, as slosh's: a step must resolve it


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
    """Parts that do not yet go together, and hinges steps cannot follow. Hinged panels and
    slosh masses both move the COM, and parts couple only through ω̇ (dynamics/parts.py):
    their translation through the COM would be missed. The panels' İ assumes a constant
    mass, which a burn breaks. A plume's moment about the hinge is not in the hinge's row."""
    hinged = [f'{b.name}.{p.name}' for b in scenario.bodies for p in b.panels if p.hinge]
    if not hinged:
        return
    if any(t.slosh is not None for t in scenario.tanks):
        raise ScenarioError(f'{source}: bodies: hinged panels ({", ".join(hinged)}) with slosh '
                            'masses in one scenario are not supported yet')
    if scenario.rcs:
        raise ScenarioError(f'{source}: bodies: hinged panels ({", ".join(hinged)}) with RCS '
                            'thrusters (actuators.thrusters) are not supported yet')
    if 'plume' in scenario.environment.enabled():
        raise ScenarioError(f'{source}: bodies: hinged panels ({", ".join(hinged)}) with plume '
                            'impingement (environment.plume) are not supported yet: a plume '
                            "can push a panel about its hinge by N·m, which the hinge's row "
                            'does not take')
    owners = [b.name for b in scenario.bodies] + hinged
    twice = sorted({n for n in owners if owners.count(n) > 1})
    if twice:  # the plates of each are found by this name
        raise ScenarioError(f'{source}: bodies: {twice[0]!r} names both a body and a hinged panel '
                            "('<body>.<panel>') or two hinged panels; rename one")
    for name, frequency, zeta in hinge_modes(scenario):
        # the fastest root of θ̈ + 2ζω θ̇ + ω² θ: ω, or ω (ζ + √(ζ² − 1)) when overdamped
        fastest = frequency * (zeta + math.sqrt(zeta * zeta - 1.0) if zeta > 1.0 else 1.0)
        if fastest > HINGE_FREQUENCY_MAX:
            raise ScenarioError(
                f'{source}: bodies: hinged panel {name!r} moves at {fastest:.4g} Hz on the free '
                f'stack ({frequency:.4g} Hz, damping ratio {zeta:.4g}); at most '
                f'{HINGE_FREQUENCY_MAX:g} Hz, which steps can follow (so stiff or so damped a '
                'hinge is a rigid panel: drop its hinge)')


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
