"""How controller torques and flow-rate commands reach the Simulator (no ROS).

One place for the rules of DESIGN.md §3, used by sim_node for live inputs and by
``refuel resim`` for recorded ones, so a re-simulation applies them exactly as the node did:

* torques: frame_id must be ``stack`` or ``stack_com``; non-finite values are rejected; the
  norm is saturated to ``max_torque``; in lockstep only the answer stamped with the awaited
  step counts; a torque older than ``control_timeout`` s of sim time drops to zero;
* flow rates: non-finite values are rejected, others clamped to the scenario's limits.

Every rejection and adjustment is counted by reason (for /diagnostics), and returned as a
``(kind, text)`` note for people, so that a node can throttle each kind on its own.
"""
import math
from collections import Counter

from .dynamics.rotation import scaled

CONTROL_FRAMES = ('stack', 'stack_com')
REJECTIONS = ('wrong_frame', 'non_finite_torque', 'non_finite_flow', 'lockstep_stamp_mismatch')


def saturate(values, limit):
    """values scaled to Euclidean norm ``limit`` if longer (the same tuple if not).

    Taken through ``scaled`` (inf/inf gave NaN before): exact in direction for any finite
    input.
    """
    big, unit, length = scaled(values)
    if big == 0.0 or length <= limit / big:  # |values| <= limit, compared without overflow
        return values
    return tuple(u * (limit / length) for u in unit)


class Commands:
    """Input state of one run: the rules above applied to ``sim``."""

    def __init__(self, sim, max_torque, control_timeout, lockstep):
        self.sim = sim
        self.max_torque = max_torque
        self.control_timeout = control_timeout
        self.lockstep = lockstep
        self.rejected = Counter()  # reason -> count
        self.adjusted = Counter()  # 'torque_saturated', 'flow_clamped' -> count
        self.received = Counter()  # 'torque', 'flow' -> messages taken (any outcome)
        self.reset()

    def reset(self, keep_controller=False):
        """Forget the held torque (after a simulator reset)."""
        self.awaiting = None  # lockstep: stamp (ns) of the step whose answer is expected
        if not keep_controller:
            self.answered = False  # some controller answered in lockstep at least once
            self.controller = 'none'  # none | fresh | stale
        self.received_at = None  # sim time at which the held torque arrived

    def torque(self, frame_id, values, stamp_ns):
        """Apply a control torque message; returns a (kind, text) note, or None."""
        self.received['torque'] += 1
        if frame_id not in CONTROL_FRAMES:
            return self._reject('wrong_frame', f'frame_id must be one of {CONTROL_FRAMES} '
                                '(torque about the COM in stack axes), got ' + repr(frame_id))
        if not all(math.isfinite(v) for v in values):
            return self._reject('non_finite_torque', f'non-finite control torque {values}')
        if self.lockstep:
            if stamp_ns != self.awaiting:
                return self._reject('lockstep_stamp_mismatch',
                                    'lockstep: torque stamped for another step ignored')
            self.awaiting = None
            self.answered = True
        limited = saturate(values, self.max_torque)
        self.sim.set_control_torque(limited)
        self.received_at = self.sim.t
        self.controller = 'fresh'
        if limited is values:
            return None
        self.adjusted['torque_saturated'] += 1
        return 'torque_saturated', (f'control torque {_show(values)} N·m saturated to the '
                                    f'{self.max_torque:g} N·m limit (norm, same direction)')

    def flow(self, rate):
        """Apply a flow-rate command (kg/s); returns a (kind, text) note, or None."""
        self.received['flow'] += 1
        if not math.isfinite(rate):
            return self._reject('non_finite_flow', f'non-finite flow-rate command {rate}')
        applied = self.sim.set_flow_rate(rate)
        if applied != rate:
            self.adjusted['flow_clamped'] += 1
            limits = self.sim.limits
            return 'flow_clamped', (f'flow-rate command {rate:g} kg/s clamped to {applied:g} '
                                    f'kg/s (scenario limits [{limits.min_rate:g}, '
                                    f'{limits.max_rate:g}])')
        reason = self.sim.flow_stop_reason
        if reason and applied != 0.0:
            return 'flow_stopped', f'flow command {applied:g} kg/s cannot run: {reason}'
        return None

    def before_step(self):
        """Drop a stale torque (free-running only); returns a (kind, text) note when it does."""
        if self.lockstep or self.control_timeout <= 0.0 or self.received_at is None:
            return None
        if self.sim.t - self.received_at <= self.control_timeout:
            return None
        self.sim.set_control_torque((0.0, 0.0, 0.0))
        self.received_at = None
        self.controller = 'stale'
        return 'controller_stale', (f'control torque older than {self.control_timeout:g} s '
                                    '(sim time): dropped to zero')

    def timed_out(self):
        """Lockstep: no answer for the awaited step in time; the last torque is held."""
        self.awaiting = None
        self.controller = 'stale'

    def _reject(self, reason, message):
        self.rejected[reason] += 1
        return reason, message


def _show(values):
    return '(' + ', '.join(f'{v:.4g}' for v in values) + ')'
