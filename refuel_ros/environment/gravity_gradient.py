"""Gravity-gradient torque (PHYSICS.md §3.1; NASA 42 GravGradFrcTrq; Harris & Lyle SP-8024)."""
from ..dynamics.generic import sqrt
from ..dynamics.vec import cross, dot


def gravity_gradient_torque(mu, r_body, inertia):
    """τ = 3 μ / R⁵ · r × (I r)  (N·m), about the COM.

    mu: m³/s²; r_body: Earth centre -> COM (m) in stack axes; inertia: 3×3 rows (kg·m²) about
    the COM in stack axes, the live I_C(t). Equivalent to 3 μ/R³ ĉ × (I ĉ).
    """
    i_r = tuple(row[0] * r_body[0] + row[1] * r_body[1] + row[2] * r_body[2] for row in inertia)
    r2 = dot(r_body, r_body)
    k = 3.0 * mu / (r2 * r2 * sqrt(r2))
    t = cross(r_body, i_r)
    return (k * t[0], k * t[1], k * t[2])
