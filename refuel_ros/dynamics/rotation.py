"""Attitude representations: Hamilton quaternions and 3-2-1 Euler angles.

Convention (PHYSICS.md §1.8, DESIGN.md §2): ``q = q_{N<-B}`` is scalar first, ``(w, x, y, z)``,
and maps body (``stack``) components into inertial (``eci``) ones: ``v_N = q ⊗ v_B ⊗ q*``.
ROS messages store the same rotation as ``(x, y, z, w)``; only messages.py reorders.

The ``*_rows`` functions work on Python floats (matrices as three row tuples): the simulator
calls them once per output sample, where numpy's per-call overhead on 3×3 arrays would cost
more than the arithmetic. The numpy-facing functions wrap them.
"""
import functools
import math

import numpy as np

from .generic import asin, atan2, clip, is_scalar, sqrt


def scaled(values):
    """(big, unit, length) with values = big * unit, the largest |component| of unit 1 and
    length = |unit| in [1, sqrt(n)]; big is 0 for a zero vector. The norm big * length of any
    finite vector, taken this way, neither overflows (1e308² is inf) nor underflows. On (N,)
    arrays of runs, each run's numbers as alone (a zero vector's unit is then NaN)."""
    if not is_scalar(values[0]):
        big = functools.reduce(np.maximum, [np.abs(v) for v in values])
        with np.errstate(divide='ignore', invalid='ignore'):
            unit = tuple(v / big for v in values)
        return big, unit, sqrt(sum(u * u for u in unit))
    big = max(abs(v) for v in values)
    if big == 0.0:
        return 0.0, tuple(values), 0.0
    unit = tuple(v / big for v in values)
    return big, unit, math.sqrt(sum(u * u for u in unit))


def normalized(values):
    """values / |values| for a finite vector, without overflow; None for a zero one (for
    arrays of runs: if any run's is zero)."""
    big, unit, length = scaled(values)
    zero = big == 0.0 if is_scalar(big) else not big.all()
    return None if zero else tuple(u / length for u in unit)


def quat_rows(q):
    """Rows of R_NB for a unit quaternion q_{N<-B} (w, x, y, z), as float tuples.

    R = (w² − v·v) E + 2 v vᵀ + 2 w [v×]   (PHYSICS.md §1.8)
    """
    w, x, y, z = q
    return ((w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z))


def euler321_of_rows(r_nb):
    """3-2-1 angles (roll, pitch, yaw) in rad of R_NB given as rows; pitch in [-pi/2, pi/2].

    R_BN = R_NBᵀ = R1(roll) R2(pitch) R3(yaw): R_BN[0][2] = −sin(pitch),
    R_BN[1][2] / R_BN[2][2] = tan(roll), R_BN[0][1] / R_BN[0][0] = tan(yaw).
    """
    return (atan2(r_nb[2][1], r_nb[2][2]), -asin(clip(r_nb[2][0], -1.0, 1.0)),
            atan2(r_nb[1][0], r_nb[0][0]))


def transpose_times(a, b):
    """aᵀ b for 3×3 matrices given as rows."""
    return tuple(tuple(a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j]
                       for j in range(3)) for i in range(3))


def times_vector(a, v):
    """a v for a 3×3 matrix given as rows."""
    return tuple(r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in a)


def transpose_times_vector(a, v):
    """aᵀ v for a 3×3 matrix given as rows (R_NBᵀ v: eci -> stack components)."""
    return tuple(a[0][i] * v[0] + a[1][i] * v[1] + a[2][i] * v[2] for i in range(3))


def rotate_to_body(q, v):
    """R_NBᵀ v (inertial -> body components) for one unit quaternion q and vector v."""
    return transpose_times_vector(quat_rows(tuple(float(c) for c in q)), v)


def rotate_to_body_many(q, v):
    """rotate_to_body for (N, 4) quaternions and (N, 3) vectors, with the same arithmetic in
    the same order, so each row equals rotate_to_body's result bit for bit."""
    rows = quat_rows(tuple(np.asarray(q, dtype=float).T))
    v = np.asarray(v, dtype=float)
    return np.stack([rows[0][i] * v[:, 0] + rows[1][i] * v[:, 1] + rows[2][i] * v[:, 2]
                     for i in range(3)], axis=1)


def quat_to_matrix(q):
    """R_NB (3, 3) of a unit quaternion q_{N<-B}."""
    return np.array(quat_rows(tuple(float(c) for c in q)))


def matrix_to_quat(r):
    """Unit quaternion (scalar first, w >= 0) of a rotation matrix R_NB (Shepperd's method)."""
    r = np.asarray(r, dtype=float)
    tr = np.trace(r)
    k = int(np.argmax((tr, r[0, 0], r[1, 1], r[2, 2])))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + tr)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(1.0 - r[0, 0] + r[1, 1] - r[2, 2])
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 - r[0, 0] - r[1, 1] + r[2, 2])
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q if q[0] >= 0.0 else -q


def euler321_to_matrix(roll, pitch, yaw):
    """R_NB for 3-2-1 angles (rad): R_BN = R1(roll) R2(pitch) R3(yaw), so R_NB = R_BNᵀ."""
    cf, sf = np.cos(roll), np.sin(roll)
    ct, st = np.cos(pitch), np.sin(pitch)
    cp, sp = np.cos(yaw), np.sin(yaw)
    r_bn = np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])
    return r_bn.T


def euler321_rates(angles, omega):
    """Time derivative (rad/s) of 3-2-1 angles for body rate omega = (p, q, r) (PHYSICS §1.8).

    Singular at pitch = ±90 deg; used for tests and plots only, never integrated by the simulator.
    """
    roll, pitch, _ = angles
    p, q, r = omega
    sf, cf = np.sin(roll), np.cos(roll)
    return np.array([
        p + (q * sf + r * cf) * np.tan(pitch),
        q * cf - r * sf,
        (q * sf + r * cf) / np.cos(pitch),
    ])


def quat_multiply(p, q):
    """Hamilton product p ⊗ q of scalar-first quaternions (4,) arrays."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw])
