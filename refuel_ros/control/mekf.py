"""Multiplicative extended Kalman filter of attitude and gyro bias (Lefferts, Markley and
Shuster 1982; Markley and Crassidis, *Fundamentals of Spacecraft Attitude Determination and
Control*, §6.2).

Estimate: q̂ (q_{eci<-stack}, scalar first) and the gyro bias b̂ (rad/s, stack axes). The
filter's state is the error x = (δθ, δb): q = q̂ ⊗ exp(δθ / 2), b = b̂ + δb, covariance P (6, 6).

Propagation over Δt with the gyro ω̃: ω̂ = ω̃ − b̂, q̂ ← q̂ ⊗ exp(ω̂ Δt / 2),
P ← Φ P Φᵀ + Q, Φ = [[exp(−[ω̂×] Δt), −I Δt], [0, I]] and Q from the angle random walk σ_v
and the rate random walk σ_u (Farrenkopf):

    Q = [[(σ_v² Δt + σ_u² Δt³ / 3) I, −σ_u² Δt² / 2 I], [−σ_u² Δt² / 2 I, σ_u² Δt I]]

with σ_v² Δt made σ_v² rate_hz Δt² when the readings are decimated (Δt > 1/rate_hz): one
reading's white noise, held over Δt.

Update with a star tracker q̃ of covariance R (rad², stack axes): the residual
δθ̃ = 2 vec(q̂* ⊗ q̃) sign(w), H = [I 0], K = P Hᵀ (H P Hᵀ + R)⁻¹, Joseph form for P, then
the error is moved into q̂ and b̂ and reset to zero.
"""
import math

import numpy as np

from ..dynamics.rotation import quat_multiply


def _cross_matrix(v):
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _rotation_vector_quat(theta):
    angle = float(np.linalg.norm(theta))
    if angle < 1e-12:
        q = np.concatenate([[1.0], 0.5 * np.asarray(theta)])
        return q / np.linalg.norm(q)
    axis = np.asarray(theta) / angle
    return np.concatenate([[math.cos(0.5 * angle)], math.sin(0.5 * angle) * axis])


class Mekf:
    """Attitude and gyro-bias estimator; None until the first star tracker reading."""

    def __init__(self, gyro_noise_density, gyro_random_walk, bias_sigma=1e-4, rate_hz=None):
        self.rate_hz = rate_hz  # the IMU's own rate: a reading's noise is N² rate_hz
        self.sigma_v = float(gyro_noise_density)
        self.sigma_u = float(gyro_random_walk)
        self.bias_sigma = float(bias_sigma)
        self.q = None
        self.bias = np.zeros(3)
        self.P = None
        self.omega = None  # the last bias-corrected rate (rad/s, stack axes)
        self.last_t = None

    @property
    def ready(self):
        return self.q is not None

    def propagate(self, t, gyro):
        """Advance to sim time t with the gyro reading ω̃ (rad/s) taken at t."""
        gyro = np.asarray(gyro, dtype=float)
        self.omega = gyro - self.bias
        if self.q is None or self.last_t is None:
            self.last_t = t
            return
        dt = t - self.last_t
        self.last_t = t
        if dt <= 0.0:
            return
        self.q = _turned(self.q, self.omega * dt)
        # Φ P Φᵀ by blocks, Φ = [[R, −Δt I], [0, I]], P = [[A, B], [Bᵀ, C]]: the same product
        # as with the 6×6 matrices, at a fraction of their numpy overhead (this runs per step)
        r = _rotation_matrix(-self.omega * dt)
        a, b, c = self.P[:3, :3], self.P[:3, 3:], self.P[3:, 3:]
        top = r @ b - dt * c
        rab = r @ a - dt * b.T
        sv, su = self.sigma_v ** 2, self.sigma_u ** 2
        # the rate of one reading is held over dt: when readings come slower than the IMU's
        # own rate (decimated), its noise N² rate_hz integrates over dt² rather than dt
        held = max(1.0, dt * self.rate_hz) if self.rate_hz else 1.0
        out = np.empty((6, 6))
        out[:3, :3] = rab @ r.T - dt * top + _DIAG * (sv * dt * held + su * dt ** 3 / 3.0)
        out[:3, 3:] = top - _DIAG * (su * dt ** 2 / 2.0)
        out[3:, :3] = out[:3, 3:].T
        out[3:, 3:] = c + _DIAG * (su * dt)
        self.P = out

    def update(self, t, measured, covariance):
        """Fuse a star tracker q̃ (w, x, y, z) of covariance R (3, 3) rad², stack axes."""
        measured = np.asarray(measured, dtype=float)
        if self.q is None:  # the first fix initialises the attitude
            self.q = measured / np.linalg.norm(measured)
            self.P = np.zeros((6, 6))
            self.P[:3, :3] = np.asarray(covariance, dtype=float)
            self.P[3:, 3:] = self.bias_sigma ** 2 * np.eye(3)
            self.last_t = t if self.last_t is None else self.last_t
            return
        conj = self.q * np.array([1.0, -1.0, -1.0, -1.0])
        dq = quat_multiply(conj, measured)
        residual = 2.0 * dq[1:] * (1.0 if dq[0] >= 0.0 else -1.0)
        h = np.hstack([np.eye(3), np.zeros((3, 3))])
        s = h @ self.P @ h.T + covariance
        gain = np.linalg.solve(s, h @ self.P).T  # P Hᵀ S⁻¹ (S symmetric)
        dx = gain @ residual
        keep = np.eye(6) - gain @ h
        self.P = keep @ self.P @ keep.T + gain @ covariance @ gain.T
        self.P = 0.5 * (self.P + self.P.T)
        self.q = quat_multiply(self.q, _rotation_vector_quat(dx[:3]))
        self.q /= np.linalg.norm(self.q)
        self.bias = self.bias + dx[3:]
        if self.omega is not None:
            self.omega = self.omega - dx[3:]

    @property
    def attitude_sigma(self):
        """1σ of the attitude error per axis (rad), or None before the first fix."""
        return None if self.P is None else np.sqrt(np.diag(self.P)[:3])


_DIAG = np.eye(3)


def _turned(q, theta):
    """q ⊗ exp(θ/2), normalised (floats: four of these numbers cost less than numpy's calls)."""
    x, y, z = (float(c) for c in theta)
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        dw, k = 1.0, 0.5
    else:
        dw, k = math.cos(0.5 * angle), math.sin(0.5 * angle) / angle
    dx, dy, dz = k * x, k * y, k * z
    w0, x0, y0, z0 = (float(c) for c in q)
    w = w0 * dw - x0 * dx - y0 * dy - z0 * dz
    xx = w0 * dx + x0 * dw + y0 * dz - z0 * dy
    yy = w0 * dy - x0 * dz + y0 * dw + z0 * dx
    zz = w0 * dz + x0 * dy - y0 * dx + z0 * dw
    n = math.sqrt(w * w + xx * xx + yy * yy + zz * zz)
    return np.array([w / n, xx / n, yy / n, zz / n])


def _rotation_matrix(theta):
    """exp([θ×]) (Rodrigues)."""
    angle = float(np.linalg.norm(theta))
    k = _cross_matrix(theta)
    if angle < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(angle) / angle * k \
        + (1.0 - math.cos(angle)) / angle ** 2 * (k @ k)
