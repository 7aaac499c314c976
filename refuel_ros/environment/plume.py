"""Thruster firing while docked: own thrust plus plume impingement (PHYSICS.md §3.4).

Free-molecular cosine-power plume: momentum-flux density at distance r and off-axis angle φ,
Π = F_T (n + 1) cosⁿ φ / (2π r²) for φ ≤ 90 deg, whose integral over a hemisphere is F_T.

Thrusters are ``scenario.Thruster`` records: body (name), nozzle position (m, stack), exhaust
direction (unit, stack axes), thrust (N), cosine exponent, specular fraction of the impinging
flow, firing windows ((t_start, t_end), ...) in sim seconds.
"""
import math

import numpy as np

from ..dynamics.generic import is_scalar, maximum, where
from ..dynamics.vec import ZERO, add, cross, dot, norm, scale, sub


def firing(thruster, t):
    """True while t (sim s) is inside one of the thruster's firing windows (for an array of
    times: an array of bools)."""
    if is_scalar(t):
        return any(start <= t < end for start, end in thruster.schedule)
    on = np.zeros(np.shape(t), dtype=bool)
    for start, end in thruster.schedule:
        on |= (start <= t) & (t < end)
    return on


def momentum_flux(thrust, exponent, distance, cos_off_axis):
    """Π (N/m²) of the cosine-power plume; 0 behind the nozzle plane."""
    if is_scalar(cos_off_axis) and cos_off_axis <= 0.0:
        return 0.0
    ahead = maximum(cos_off_axis, 0.0)
    return thrust * (exponent + 1.0) * ahead ** exponent / (2.0 * math.pi * (distance * distance))


def impingement_force(thruster, facet):
    """Force (N, stack axes) of the plume on one facet, at the facet centroid.

    F = Π A cos α [(1 − ε) û + 2 ε cos α (−n̂)], û the radial flow direction from the nozzle,
    cos α = −û·n̂ > 0 (facet facing the nozzle), ε the specular fraction.
    """
    d = sub(facet.centroid, thruster.position)
    distance = norm(d)
    one = is_scalar(distance)  # one run, or each argument an array of runs (simulation/batched.py)
    if one and distance == 0.0:
        return ZERO
    seen = where(distance > 0.0, distance, 1.0)  # a batch: a facet at the nozzle takes none
    u = scale(1.0 / seen, d)
    cos_alpha = -dot(u, facet.normal)
    flux = momentum_flux(thruster.thrust, thruster.exponent, seen, dot(u, thruster.direction))
    if one and (cos_alpha <= 0.0 or flux == 0.0):
        return ZERO
    eps = thruster.specular
    k = flux * facet.area * maximum(cos_alpha, 0.0)
    if not one:
        k = where(distance > 0.0, k, 0.0)
    return add(scale(k * (1.0 - eps), u), scale(-2.0 * k * eps * cos_alpha, facet.normal))


def plume_force_torque(t, thrusters, facets, com):
    """(force N, torque N·m about com), stack axes, of every thruster firing at time t: its own
    reaction −F_T d̂ at the nozzle plus the impingement on the other bodies' facets."""
    force, torque = ZERO, ZERO
    for th in thrusters:
        on = firing(th, t)
        if is_scalar(t) and not on:
            continue
        mask = None if is_scalar(t) else on  # an array of times: those when it fires
        reaction = _masked(scale(-th.thrust, th.direction), mask)
        force = add(force, reaction)
        torque = add(torque, cross(sub(th.position, com), reaction))
        force, torque = _impinge(th, facets, com, force, torque, mask)
    return force, torque


def impingement_force_torque(thrusters, facets, com):
    """(force N, torque N·m about com), stack axes, of the plumes of thrusters (all firing)
    on the facets of the bodies other than each thruster's own."""
    force, torque = ZERO, ZERO
    for th in thrusters:
        force, torque = _impinge(th, facets, com, force, torque)
    return force, torque


def _masked(vector, mask):
    return vector if mask is None else tuple(where(mask, c, 0.0) for c in vector)


def _impinge(th, facets, com, force, torque, mask=None):
    for f in facets:
        if f.body == th.body:
            continue
        fi = _masked(impingement_force(th, f), mask)
        force = add(force, fi)
        torque = add(torque, cross(sub(f.centroid, com), fi))
    return force, torque
