"""Star tracker: the attitude with noise across and about its boresight, and outages while the
Sun is inside its exclusion cone.

The error is a small rotation δθ in the tracker's own axes (u, v across the boresight b, b
along it): δθ = (σ_cross η1, σ_cross η2, σ_roll η3), turned into stack axes, and the measured
attitude is q̃ = q ⊗ exp(δθ / 2) (a body-frame error, as a multiplicative EKF models it).
The tracker reads nothing while the angle between b (in eci) and the Sun direction is below
the exclusion half-angle; without an orbit there is no Sun and no outage.
"""
import math

import numpy as np

from ..dynamics.rotation import quat_multiply


def boresight_axes(boresight):
    """(3, 3) rows u, v, b: an orthonormal frame with b along the boresight (stack axes)."""
    b = np.asarray(boresight, dtype=float)
    b = b / np.linalg.norm(b)
    seed = np.eye(3)[int(np.argmin(np.abs(b)))]
    u = np.cross(b, seed)
    u /= np.linalg.norm(u)
    return np.array([u, np.cross(b, u), b])


def small_rotation(theta):
    """Unit quaternion (w, x, y, z) of the rotation vector theta (rad)."""
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    axis = np.asarray(theta) / angle
    return np.concatenate([[math.cos(0.5 * angle)], math.sin(0.5 * angle) * axis])


class StarTracker:
    """One star tracker (scenario.StarTracker spec) drawing from its own numpy Generator."""

    def __init__(self, spec, rng):
        self.spec = spec
        self.rng = rng
        self.axes = boresight_axes(spec.boresight)
        sigma = np.array([spec.noise_cross, spec.noise_cross, spec.noise_roll])
        self.sigma = sigma
        # covariance of δθ in stack axes: Aᵀ diag(σ²) A (rad²)
        self.covariance = self.axes.T @ np.diag(sigma ** 2) @ self.axes

    def blinded(self, r_nb, sun_eci):
        """Whether the Sun (unit vector from the stack, eci, or None) is inside the cone."""
        if sun_eci is None or self.spec.sun_exclusion <= 0.0:
            return False
        b_eci = np.asarray(r_nb) @ self.axes[2]
        return float(np.dot(b_eci, sun_eci)) > math.cos(self.spec.sun_exclusion)

    def read(self, q, r_nb, sun_eci):
        """Measured q_{eci<-stack} (w, x, y, z), or None in an outage. Draws three normals per
        reading, outages included, so that the noise sequence never depends on them."""
        draws = self.rng.standard_normal(3)
        if self.blinded(r_nb, sun_eci):
            return None
        error = self.axes.T @ (self.sigma * draws)
        measured = quat_multiply(np.asarray(q, dtype=float), small_rotation(error))
        return measured / np.linalg.norm(measured) * (1.0 if measured[0] >= 0.0 else -1.0)
