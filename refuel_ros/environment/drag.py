"""Atmospheric drag on the facet model (PHYSICS.md §3.2; NASA 42 AeroFrcTrq)."""
from ..dynamics.generic import is_scalar, maximum, where
from ..dynamics.vec import ZERO, cross, norm, sub
from .facets import FacetTable, facet_sum


def drag_force_torque(density, v_rel, facets, com, cd):
    """(force N, torque N·m about com) in stack axes.

    density kg/m³; v_rel: velocity of the stack relative to the co-rotating atmosphere (m/s,
    stack axes); facets: Facet sequence; com: m, stack coordinates; cd: drag coefficient.
    Each facet facing the flow (n̂·v̂ > 0) takes F_i = −½ ρ C_D A_i (n̂·v̂) |v| v at its centroid;
    the torque is Σ (c_i − com) × F_i. facets: Facets (one run: a loop, written out, as
    this runs at every stage) or a FacetTable (a batch: every facet at once, in the same order).
    """
    speed = norm(v_rel)
    one = is_scalar(speed)  # one run, or each argument an array of runs (simulation/batched.py)
    if one and (speed == 0.0 or density == 0.0):
        return ZERO, ZERO
    vx, vy, vz = v_rel
    ux, uy, uz = vx / speed, vy / speed, vz / speed
    q = -0.5 * density * cd * speed
    if isinstance(facets, FacetTable):  # a batch: every facet at once, summed in order
        a = _wetted(facets, ux, uy, uz)
        area = facet_sum(a)
        mx, my, mz = (facet_sum(a * c) for c in facets.centroid)
    else:
        area = mx = my = mz = 0.0  # projected area, and Σ A_i cos_i c_i
        for f in facets:
            a = _wetted(f, ux, uy, uz, one)
            if a is None:
                continue  # the facet faces away from the flow
            cx, cy, cz = f.centroid
            area += a
            mx, my, mz = mx + a * cx, my + a * cy, mz + a * cz
    force = (q * area * vx, q * area * vy, q * area * vz)
    if one and area == 0.0:
        return force, ZERO
    # All facet forces are parallel to v: torque = (p_cp − com) × F, p_cp the area-weighted
    # centre of pressure (PHYSICS.md §3.2).
    wet = area > 0.0
    area = where(wet, area, 1.0)
    torque = cross(sub((mx / area, my / area, mz / area), com), force)
    return force, torque if one else tuple(where(wet, c, 0.0) for c in torque)


def _wetted(f, ux, uy, uz, one=False):
    """A_i cos_i of facet f toward the flow û (or of every facet of a FacetTable); None for
    one run's facet that faces away."""
    nx, ny, nz = f.normal
    cos = nx * ux + ny * uy + nz * uz
    if one and cos <= 0.0:
        return None
    return f.area * maximum(cos, 0.0)
