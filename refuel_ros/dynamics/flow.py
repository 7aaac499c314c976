"""The flow schedule: what ṁ is at any time, given the command, the ramp and the tank limits.

ṁ is piecewise linear: constant between commands, or a ramp of ``ramp_s`` toward a new
command. Within one piece x(t) is quadratic, so the time a tank limit is reached is solved in
closed form (stack.FlowLimits.time_to_bound) and the integrators split their steps there.
"""
import math


class FlowSchedule:
    """The commanded flow (kg/s, donor -> receiver) as a ramp (t0, ṁ(t0), target)."""

    def __init__(self, limits, ramp_s):
        self.limits = limits
        self.ramp_s = ramp_s
        self.reset(0.0)

    def reset(self, rate):
        """At t = 0: with a ramp the valve opens at t = 0; without one the flow already runs."""
        self.ramp = (0.0, 0.0 if self.ramp_s > 0.0 else rate, rate)
        self.command = rate

    def set(self, t, rate):
        """A new command at t (already clamped): the ramp restarts from where it is."""
        self.ramp = (t, self.raw(t), rate)
        self.command = rate

    def raw(self, t):
        """The (ramped) command at t, before the tank limits."""
        t0, r0, r1 = self.ramp
        if self.ramp_s <= 0.0 or t >= t0 + self.ramp_s:
            return r1
        return r0 + (r1 - r0) * (t - t0) / self.ramp_s

    def segment(self, t, x):
        """(ṁ at t, m̈, end of this constant-m̈ piece) with the tank limits applied."""
        t0, r0, r1 = self.ramp
        raw, slope, end = r1, 0.0, math.inf
        if self.ramp_s <= 0.0:  # the common case, a few comparisons per step
            limits = self.limits
            if (r1 > 0.0 and x >= limits.high) or (r1 < 0.0 and x <= limits.low):
                return 0.0, 0.0, end
            return r1, 0.0, end
        if t < t0 + self.ramp_s and r0 != r1:
            raw, slope, end = self.raw(t), (r1 - r0) / self.ramp_s, t0 + self.ramp_s
        up = raw > 0.0 or (raw == 0.0 and slope > 0.0)
        down = raw < 0.0 or (raw == 0.0 and slope < 0.0)
        if (up and x >= self.limits.high) or (down and x <= self.limits.low):
            if slope * raw < 0.0:  # ramping back through zero: free again then
                end = min(end, t - raw / slope)
            return 0.0, 0.0, end
        return raw, slope, end
