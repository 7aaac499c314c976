"""Equations of motion of the closed, collinear docked stack (PHYSICS.md §1.5, Eq. 3).

    I_C ω̇ = τ − İ_C ω − ω × (I_C ω)          ω: rate of stack w.r.t. eci, stack axes (rad/s)
    q̇ = ½ q ⊗ (0, ω)                          q = q_{eci<-stack}, Hamilton, scalar first
    ẋ = ṁ                                     x: mass moved from donor to receiver (kg)

The state is the tuple (qw, qx, qy, qz, ωx, ωy, ωz, x). The functions below work on plain floats
instead of small numpy arrays: a 3×3 solve in numpy costs more in call overhead than in
arithmetic, and this loop runs four times per step (bench/bench_dynamics.py measures it).
Symmetric tensors travel as 6-tuples (xx, yy, zz, xy, xz, yz). With an orbit the Simulator
appends r and v and builds the full right-hand side around ``rates``.
"""
from .generic import pow_half


def sym6(matrix):
    """(3, 3) symmetric array -> 6-tuple (xx, yy, zz, xy, xz, yz) of floats."""
    m = matrix
    return (float(m[0, 0]), float(m[1, 1]), float(m[2, 2]),
            float(m[0, 1]), float(m[0, 2]), float(m[1, 2]))


def inverse6(s):
    """Inverse of a symmetric positive-definite tensor given as a 6-tuple (cofactors)."""
    a, b, c, d, e, f = s
    ca = b * c - f * f
    cb = a * c - e * e
    cc = a * b - d * d
    cd = e * f - d * c
    ce = d * f - b * e
    cf = d * e - a * f
    det = a * ca + d * cd + e * ce
    return (ca / det, cb / det, cc / det, cd / det, ce / det, cf / det)


def rates(state, inertia, inertia_dot, inertia_inv, torque):
    """d/dt of the state (without ẋ) for 6-tuple I, İ, I⁻¹ and torque (N·m, stack axes)."""
    q0, q1, q2, q3, wx, wy, wz = state[:7]
    a, b, c, d, e, f = inertia
    da, db, dc, dd, de, df = inertia_dot
    hx = a * wx + d * wy + e * wz
    hy = d * wx + b * wy + f * wz
    hz = e * wx + f * wy + c * wz
    rx = torque[0] - (da * wx + dd * wy + de * wz) - (wy * hz - wz * hy)
    ry = torque[1] - (dd * wx + db * wy + df * wz) - (wz * hx - wx * hz)
    rz = torque[2] - (de * wx + df * wy + dc * wz) - (wx * hy - wy * hx)
    ia, ib, ic, id_, ie, if_ = inertia_inv
    return (
        -0.5 * (q1 * wx + q2 * wy + q3 * wz),
        0.5 * (q0 * wx + q2 * wz - q3 * wy),
        0.5 * (q0 * wy + q3 * wx - q1 * wz),
        0.5 * (q0 * wz + q1 * wy - q2 * wx),
        ia * rx + id_ * ry + ie * rz,
        id_ * rx + ib * ry + if_ * rz,
        ie * rx + if_ * ry + ic * rz,
    )


def quaternion_rate(q, w):
    """q̇ = ½ q ⊗ (0, ω) for q scalar first and ω (rad/s, stack axes)."""
    q0, q1, q2, q3 = q
    wx, wy, wz = w
    return (-0.5 * (q1 * wx + q2 * wy + q3 * wz), 0.5 * (q0 * wx + q2 * wz - q3 * wy),
            0.5 * (q0 * wy + q3 * wx - q1 * wz), 0.5 * (q0 * wz + q1 * wy - q2 * wx))


class InertiaPolynomial:
    """I_C(x), İ_C(x, ẋ) and I_C⁻¹(x) as 6-tuples from TransferInertia coefficients."""

    __slots__ = ('c0', 'c1', 'c2')

    def __init__(self, transfer_inertia):
        self.c0 = sym6(transfer_inertia.c0)
        self.c1 = sym6(transfer_inertia.c1)
        self.c2 = sym6(transfer_inertia.c2)

    def at(self, x, xdot):
        """(I, İ, I⁻¹) as 6-tuples after x kg moved at xdot kg/s."""
        p0, p1, p2, p3, p4, p5 = self.c0
        r0, r1, r2, r3, r4, r5 = self.c1
        s0, s1, s2, s3, s4, s5 = self.c2
        inertia = (p0 + x * (r0 + x * s0), p1 + x * (r1 + x * s1), p2 + x * (r2 + x * s2),
                   p3 + x * (r3 + x * s3), p4 + x * (r4 + x * s4), p5 + x * (r5 + x * s5))
        x2 = 2.0 * x
        rate = (xdot * (r0 + x2 * s0), xdot * (r1 + x2 * s1), xdot * (r2 + x2 * s2),
                xdot * (r3 + x2 * s3), xdot * (r4 + x2 * s4), xdot * (r5 + x2 * s5))
        return inertia, rate, inverse6(inertia)


def _axpy(y, a, k):
    """y + a·k for a 7-element state prefix (x is advanced separately)."""
    return (y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3],
            y[4] + a * k[4], y[5] + a * k[5], y[6] + a * k[6])


def rk4_step(state, h, xdot, torque, inertia, torque_fn=None, t=0.0):
    """One classical RK4 step of length h (s) with the flow xdot (kg/s) held constant.

    torque: (3,) N·m held over the step; torque_fn(t, state, inertia6) -> (3,) N·m, if given,
    is added at every stage (disturbances that depend on attitude). x is advanced exactly
    (ẋ is constant), so I, İ and I⁻¹ are needed only at t, t + h/2 and t + h.
    Returns the new state tuple with q renormalised.
    """
    x0 = state[7]
    half = 0.5 * h
    begin = inertia.at(x0, xdot)
    middle = inertia.at(x0 + half * xdot, xdot)
    end = inertia.at(x0 + h * xdot, xdot)
    if torque_fn is None:
        k1 = rates(state, *begin, torque)
        s2 = _axpy(state, half, k1)
        k2 = rates(s2, *middle, torque)
        s3 = _axpy(state, half, k2)
        k3 = rates(s3, *middle, torque)
        k4 = rates(_axpy(state, h, k3), *end, torque)
    else:
        def tau(ti, s, props):
            extra = torque_fn(ti, s, props[0])
            return (torque[0] + extra[0], torque[1] + extra[1], torque[2] + extra[2])
        k1 = rates(state, *begin, tau(t, state, begin))
        s2 = _axpy(state, half, k1)
        k2 = rates(s2, *middle, tau(t + half, s2, middle))
        s3 = _axpy(state, half, k2)
        k3 = rates(s3, *middle, tau(t + half, s3, middle))
        s4 = _axpy(state, h, k3)
        k4 = rates(s4, *end, tau(t + h, s4, end))
    sixth = h / 6.0
    w = state[0] + sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
    x = state[1] + sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
    y = state[2] + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
    z = state[3] + sixth * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
    norm = pow_half(w * w + x * x + y * y + z * z)
    return (w / norm, x / norm, y / norm, z / norm,
            state[4] + sixth * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
            state[5] + sixth * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
            state[6] + sixth * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
            x0 + h * xdot)
