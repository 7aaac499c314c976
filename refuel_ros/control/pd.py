"""The example controller's law: attitude hold with rate damping (quaternion feedback, Wie
§7.3),

    τ = −kp · 2 sign(q_e,w) q_e,xyz − kd · ω,     q_e = q_target* ⊗ q   (stack axes, N·m)

with q and q_target rotations of stack w.r.t. eci, scalar first.
"""
from ..dynamics.generic import all_finite, where
from ..dynamics.rotation import normalized


def pd_torque(q, q_target, omega, kp, kd):
    """τ (N·m, stack axes) for attitude q and target q_target (w, x, y, z), rate omega (rad/s)."""
    tw, tx, ty, tz = q_target
    w, x, y, z = q
    # q_e = q_target* ⊗ q (Hamilton): the rotation still to undo, in stack axes
    ew = tw * w + tx * x + ty * y + tz * z
    ex = tw * x - tx * w - ty * z + tz * y
    ey = tw * y + tx * z - ty * w - tz * x
    ez = tw * z - tx * y + ty * x - tz * w
    sign = where(ew >= 0.0, 1.0, -1.0)  # the shorter way round
    return tuple(-kp * 2.0 * sign * e - kd * wi for e, wi in zip((ex, ey, ez), omega))


class PdLaw:
    """The PD law with its gains and target (None: hold the first attitude it is given)."""

    def __init__(self, kp, kd, target=None):
        self.kp, self.kd = float(kp), float(kd)
        self.target = None if target is None else normalized(tuple(target))

    def torque(self, q, omega):
        """τ (N·m, stack axes), or None for a state that is not usable (non-finite, zero q,
        or a torque that overflows). q and omega may hold (N,) arrays of runs: a batch of
        laws, each run's target its own first attitude (None if any run's is unusable)."""
        if not all_finite(tuple(q) + tuple(omega)):
            return None
        q = normalized(tuple(q))
        if q is None:
            return None
        if self.target is None:
            self.target = q
        torque = pd_torque(q, self.target, omega, self.kp, self.kd)
        return torque if all_finite(torque) else None
