"""Solar radiation pressure on the facet model (PHYSICS.md §3.3; NASA 42 SolPressFrcTrq)."""
from ..dynamics.generic import is_scalar, maximum
from ..dynamics.vec import ZERO


def srp_force_torque(pressure, sun_body, facets, com):
    """(force N, torque N·m about com) in stack axes.

    pressure: N/m² at the spacecraft (0 in shadow); sun_body: unit vector spacecraft -> Sun in
    stack axes; each lit facet (cos θ = n̂·ŝ > 0) takes
    F_i = −P A_i cos θ [(1 − ρ_s) ŝ + 2 (ρ_s cos θ + ρ_d / 3) n̂] at its centroid; the torque
    is Σ (c_i − com) × F_i. (Loops are written out: this runs at every integrator stage.)
    """
    one = is_scalar(pressure)  # one run, or each argument an array of runs (study/batch.py)
    if one and pressure == 0.0:
        return ZERO, ZERO
    sx, sy, sz = sun_body
    fx = fy = fz = tx = ty = tz = 0.0
    for f in facets:
        nx, ny, nz = f.normal
        cos = nx * sx + ny * sy + nz * sz
        if one and cos <= 0.0:
            continue  # the facet faces away from the Sun
        cos = maximum(cos, 0.0)
        k = -pressure * f.area * cos
        ks = k * (1.0 - f.specular)
        kn = k * 2.0 * (f.specular * cos + f.diffuse / 3.0)
        gx, gy, gz = ks * sx + kn * nx, ks * sy + kn * ny, ks * sz + kn * nz
        cx, cy, cz = f.centroid[0] - com[0], f.centroid[1] - com[1], f.centroid[2] - com[2]
        fx, fy, fz = fx + gx, fy + gy, fz + gz
        tx, ty, tz = tx + cy * gz - cz * gy, ty + cz * gx - cx * gz, tz + cx * gy - cy * gx
    return (fx, fy, fz), (tx, ty, tz)
