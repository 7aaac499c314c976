"""How controller torques and flow-rate commands reach the Simulator (no ROS).

One place for the rules of DESIGN.md §3, used by sim_node for live inputs and by
``refuel resim`` for recorded ones, so a re-simulation applies them exactly as the node did:

* torques: frame_id must be ``stack`` or ``stack_com``; non-finite values are rejected; the
  norm is saturated to ``max_torque``; in lockstep only the answer stamped with the awaited
  step counts; a torque older than ``control_timeout`` s of sim time drops to zero;
* flow rates: non-finite values are rejected, others clamped to the scenario's limits;
* wheel torques (sensor_msgs/JointState ``name`` and ``effort``): every name must be one of the
  scenario's wheels, names unique and as many efforts as names; non-finite values are rejected;
  each effort is clamped to its wheel's max_torque; wheels not named keep their command. Stamps
  and the timeout as for torques.

* thruster on-times (JointState ``name`` and ``effort``, s): names and sizes as for wheels;
  non-finite or negative on-times are rejected; an on-time beyond the coming step is cut to it
  (``thruster_on_time_clamped``), one shorter than the thruster's min_on_s is not fired
  (``thruster_below_min_on``). They apply to the coming step only (pulse-width modulation:
  every step is commanded anew); thrusters not named do not fire.

In lockstep any command stamped with the awaited step's time answers that step, and further
commands with the same stamp (a torque and a wheel command) still apply to it.

Every rejection and adjustment is counted by reason (for /diagnostics), and returned as a
``(kind, text)`` note for people, so that a node can throttle each kind on its own.
"""
import math
from collections import Counter

import numpy as np

from .dynamics.generic import is_scalar
from .dynamics.rotation import scaled

CONTROL_FRAMES = ('stack', 'stack_com')
# kind -> (plural, where a scenario has them, what the efforts are, the non-finite reason)
JOINTS = {'wheel': ('wheels', 'reaction wheels (actuators.reaction_wheels)', 'efforts',
                    'non_finite_wheel_torque'),
          'thruster': ('thrusters', 'thrusters (actuators.thrusters)', 'on-times',
                       'non_finite_on_time')}
REJECTIONS = ('wrong_frame', 'non_finite_torque', 'non_finite_flow', 'lockstep_stamp_mismatch',
              'no_wheels', 'unknown_wheel', 'wrong_size', 'non_finite_wheel_torque',
              'no_thrusters', 'unknown_thruster', 'non_finite_on_time', 'negative_on_time')
# inputs taken but changed to fit a rule (counted in Commands.adjusted)
ADJUSTMENTS = ('torque_saturated', 'flow_clamped', 'wheel_torque_saturated',
               'thruster_on_time_clamped', 'thruster_below_min_on')


def saturate(values, limit):
    """values scaled to Euclidean norm ``limit`` if longer (the same tuple if not).

    Taken through ``scaled`` (inf/inf gave NaN before): exact in direction for any finite
    input.
    """
    big, unit, length = scaled(values)
    if not is_scalar(big):  # (N,) arrays of runs: each run's values as alone
        with np.errstate(divide='ignore', invalid='ignore'):
            keep = (big == 0.0) | (length <= limit / big)
            return tuple(np.where(keep, v, u * (limit / length)) for v, u in zip(values, unit))
    if big == 0.0 or length <= limit / big:  # |values| <= limit, compared without overflow
        return values
    return tuple(u * (limit / length) for u in unit)


class Commands:
    """Input state of one run: the rules above applied to ``sim``."""

    def __init__(self, sim, max_torque, control_timeout, lockstep, step_s=math.inf):
        self.sim = sim
        self.step_s = step_s  # the coming step's length: the longest on-time
        self.max_torque = max_torque
        self.control_timeout = control_timeout
        self.lockstep = lockstep
        self.rejected = Counter()  # reason -> count
        self.adjusted = Counter()  # one of ADJUSTMENTS -> count
        self.received = Counter()  # 'torque', 'flow' -> messages taken (any outcome)
        self.reset()

    def reset(self, keep_controller=False):
        """Forget the held torque (after a simulator reset)."""
        self.awaiting = None  # lockstep: stamp (ns) of the step whose answer is expected
        if not keep_controller:
            self.answered = False  # some controller answered in lockstep at least once
            self.controller = 'none'  # none | fresh | stale
        self.received_at = None  # sim time at which the held torque arrived
        self.wheels_at = None  # ... and the held wheel torques
        self.answered_stamp = None  # lockstep: the step already answered

    def torque(self, frame_id, values, stamp_ns):
        """Apply a control torque message; returns a (kind, text) note, or None."""
        self.received['torque'] += 1
        if frame_id not in CONTROL_FRAMES:
            return self._reject('wrong_frame', f'frame_id must be one of {CONTROL_FRAMES} '
                                '(torque about the COM in stack axes), got ' + repr(frame_id))
        if not all(math.isfinite(v) for v in values):
            return self._reject('non_finite_torque', f'non-finite control torque {values}')
        if not self._answers(stamp_ns):
            return self._reject('lockstep_stamp_mismatch',
                                'lockstep: torque stamped for another step ignored')
        limited = saturate(values, self.max_torque)
        self.sim.set_control_torque(limited)
        self.received_at = self.sim.t
        self.controller = 'fresh'
        if limited is values:
            return None
        self.adjusted['torque_saturated'] += 1
        return 'torque_saturated', (f'control torque {_show(values)} N·m saturated to the '
                                    f'{self.max_torque:g} N·m limit (norm, same direction)')

    def wheel_torques(self, names, efforts, stamp_ns):
        """Apply a wheel command (JointState names and efforts, N·m); returns a note or None."""
        self.received['wheels'] += 1
        known = self.sim.wheel_names
        names, efforts = list(names), list(efforts)
        problem = self._joint_problem('wheel', names, efforts, known)
        if problem:
            return problem
        if not self._answers(stamp_ns):
            return self._reject('lockstep_stamp_mismatch',
                                'lockstep: wheel command stamped for another step ignored')
        held = dict(zip(known, self.sim.wheels.commanded))
        held.update(zip(names, efforts))
        wanted = tuple(held[n] for n in known)
        applied = self.sim.set_wheel_torques(wanted)
        self.wheels_at = self.sim.t
        self.controller = 'fresh'
        if applied == wanted:
            return None
        self.adjusted['wheel_torque_saturated'] += 1
        return 'wheel_torque_saturated', (f'wheel torques {_show(wanted)} N·m clamped to '
                                          f'{_show(applied)} (each wheel\'s max_torque)')

    def thrusters(self, names, on_times, stamp_ns):
        """Fire thrusters for the coming step (JointState names and efforts = on-times, s);
        returns a (kind, text) note, or None."""
        self.received['thrusters'] += 1
        names, on_times = list(names), list(on_times)
        problem = self._joint_problem('thruster', names, on_times, self.sim.rcs_names)
        if problem:
            return problem
        if min(on_times, default=0.0) < 0.0:
            return self._reject('negative_on_time', f'negative on-times {on_times}')
        if not self._answers(stamp_ns):
            return self._reject('lockstep_stamp_mismatch',
                                'lockstep: thruster command stamped for another step ignored')
        wanted = dict(zip(names, on_times))
        applied, notes = [], []
        for spec in self.sim.scenario.rcs:
            t = min(wanted.get(spec.name, 0.0), self.step_s)
            if t < wanted.get(spec.name, 0.0):
                self.adjusted['thruster_on_time_clamped'] += 1
                notes.append(('thruster_on_time_clamped', f'on-time of {spec.name} cut to the '
                              f'step, {self.step_s:g} s'))
            if 0.0 < t < spec.min_on_s:
                self.adjusted['thruster_below_min_on'] += 1
                notes.append(('thruster_below_min_on', f'{spec.name}: {t:g} s is shorter than '
                              f'its min_on_s {spec.min_on_s:g} s: not fired'))
                t = 0.0
            applied.append(t)
        self.sim.fire(applied)
        self.controller = 'fresh'
        return notes[0] if notes else None

    def _joint_problem(self, kind, names, values, known):
        """The rejection note of a JointState command to the scenario's wheels or thrusters
        (kind 'wheel' or 'thruster'), or None: names known and unique, one finite value each."""
        plural, where, what, non_finite = JOINTS[kind]
        if not known:
            return self._reject(f'no_{plural}', f'{kind} command ignored: this scenario has '
                                f'no {where}')
        unknown = [n for n in names if n not in known]
        if unknown:
            return self._reject(f'unknown_{kind}', f'{kind} command names {_names(unknown)} '
                                f'not among the {plural} {_names(known)}: ignored')
        if not names or len(set(names)) != len(names) or len(values) != len(names):
            return self._reject('wrong_size', f'{kind} command with {len(names)} names (unique '
                                f'ones expected) and {len(values)} {what}: ignored')
        if not all(math.isfinite(v) for v in values):
            return self._reject(non_finite, f'non-finite {what} {_show(values[:12])}')
        return None

    def _answers(self, stamp_ns):
        """Lockstep: whether a command stamped stamp_ns answers the awaited step (or the one
        just answered); always true free-running."""
        if not self.lockstep:
            return True
        if stamp_ns == self.awaiting:
            self.awaiting = None
            self.answered = True
            self.answered_stamp = stamp_ns
            return True
        return self.awaiting is None and stamp_ns == self.answered_stamp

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
        """Drop a stale torque or wheel command (free-running only); returns a (kind, text)
        note when it does."""
        if self.lockstep or self.control_timeout <= 0.0:
            return None
        what = []
        if self._stale(self.received_at):
            self.sim.set_control_torque((0.0, 0.0, 0.0))
            self.received_at = None
            what.append('control torque')
        if self._stale(self.wheels_at):
            self.sim.set_wheel_torques((0.0,) * len(self.sim.wheel_names))
            self.wheels_at = None
            what.append('wheel torques')
        if not what:
            return None
        self.controller = 'stale'
        return 'controller_stale', (f'{" and ".join(what)} older than '
                                    f'{self.control_timeout:g} s (sim time): dropped to zero')

    def _stale(self, since):
        return since is not None and self.sim.t - since > self.control_timeout

    def timed_out(self):
        """Lockstep: no answer for the awaited step in time; the last torque is held."""
        self.awaiting = None
        self.controller = 'stale'

    def _reject(self, reason, message):
        self.rejected[reason] += 1
        return reason, message


def _show(values):
    return '(' + ', '.join(f'{v:.4g}' for v in values) + ')'


def _names(names, shown=4, chars=40):
    """A few joint names for a message, each clipped (anyone on the domain sends them)."""
    cut = [n if len(n) <= chars else n[:chars] + '…' for n in list(names)[:shown]]
    return repr(cut)[:-1] + (', …]' if len(names) > shown else ']')
