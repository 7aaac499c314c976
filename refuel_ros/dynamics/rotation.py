"""Attitude representations: Hamilton quaternions and 3-2-1 Euler angles.

Convention (PHYSICS.md §1.8, DESIGN.md §2): ``q = q_{N<-B}`` is scalar first, ``(w, x, y, z)``,
and maps body (``stack``) components into inertial (``eci``) ones: ``v_N = q ⊗ v_B ⊗ q*``.
ROS messages store the same rotation as ``(x, y, z, w)``; only ``ros/`` reorders.
"""
import numpy as np


def quat_multiply(p, q):
    """Hamilton product ``p ⊗ q`` of two scalar-first quaternions, shape (4,)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array([
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    ])


def quat_conjugate(q):
    """Inverse rotation of a unit quaternion."""
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_to_matrix(q):
    """Rotation matrix R_NB (body -> inertial) of unit quaternion(s) q_{N<-B}, shape (..., 4).

    R = (w² − v·v) E + 2 v vᵀ + 2 w [v×]   (PHYSICS.md §1.8). Returns shape (..., 3, 3).
    """
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def matrix_to_quat(r):
    """Unit quaternion (scalar first, w >= 0) of a rotation matrix R_NB (Shepperd's method)."""
    r = np.asarray(r, dtype=float)
    tr = np.trace(r)
    candidates = (tr, r[0, 0], r[1, 1], r[2, 2])
    k = int(np.argmax(candidates))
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


def matrix_to_euler321(r_nb):
    """3-2-1 angles (roll, pitch, yaw) in rad of R_NB (..., 3, 3); pitch in [-pi/2, pi/2]."""
    r_bn = np.swapaxes(np.asarray(r_nb, dtype=float), -1, -2)
    pitch = -np.arcsin(np.clip(r_bn[..., 0, 2], -1.0, 1.0))
    roll = np.arctan2(r_bn[..., 1, 2], r_bn[..., 2, 2])
    yaw = np.arctan2(r_bn[..., 0, 1], r_bn[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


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
