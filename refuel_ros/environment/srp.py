"""Solar radiation pressure on the facet model (PHYSICS.md §3.3; NASA 42 SolPressFrcTrq)."""
from ..dynamics.generic import is_scalar, maximum
from ..dynamics.vec import ZERO, cross
from .facets import FacetTable, facet_sum


def srp_force_torque(pressure, sun_body, facets, com):
    """(force N, torque N·m about com) in stack axes.

    pressure: N/m² at the spacecraft (0 in shadow); sun_body: unit vector spacecraft -> Sun in
    stack axes; each lit facet (cos θ = n̂·ŝ > 0) takes
    F_i = −P A_i cos θ [(1 − ρ_s) ŝ + 2 (ρ_s cos θ + ρ_d / 3) n̂] at its centroid; the torque
    is Σ (c_i − com) × F_i. facets: Facets (one run: a loop, written out, as this runs at every
    integrator stage) or a FacetTable (a batch of runs: every facet at once, the same terms
    summed in the same order).
    """
    one = is_scalar(pressure)  # one run, or each argument an array of runs (simulation/batched.py)
    if one and pressure == 0.0:
        return ZERO, ZERO
    if isinstance(facets, FacetTable):
        return _summed(_facet_force(pressure, sun_body, facets), facets.centroid, com)
    force = torque = ZERO
    for f in facets:
        g = _facet_force(pressure, sun_body, f, one)
        if g is not None:
            c = (f.centroid[0] - com[0], f.centroid[1] - com[1], f.centroid[2] - com[2])
            t = cross(c, g)
            force = (force[0] + g[0], force[1] + g[1], force[2] + g[2])
            torque = (torque[0] + t[0], torque[1] + t[1], torque[2] + t[2])
    return force, torque


def _facet_force(pressure, sun_body, f, one=False):
    """F_i of facet f (or of every facet of a FacetTable); None for one run's facet that
    faces away from the Sun."""
    sx, sy, sz = sun_body
    nx, ny, nz = f.normal
    cos = nx * sx + ny * sy + nz * sz
    if one and cos <= 0.0:
        return None
    cos = maximum(cos, 0.0)
    k = -pressure * f.area * cos
    ks = k * (1.0 - f.specular)
    kn = k * 2.0 * (f.specular * cos + f.diffuse / 3.0)
    return ks * sx + kn * nx, ks * sy + kn * ny, ks * sz + kn * nz


def _summed(g, centroid, com):
    """(Σ g_i, Σ (c_i − com) × g_i) over a FacetTable's facets, in facet order."""
    c = tuple(p - q for p, q in zip(centroid, com))
    return tuple(facet_sum(x) for x in g), tuple(facet_sum(x) for x in cross(c, g))
