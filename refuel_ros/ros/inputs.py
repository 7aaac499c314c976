"""Checks on incoming commands: what sim_node accepts, clamps or rejects, and counts of each."""
import math
from collections import Counter

CONTROL_FRAMES = ('stack', 'stack_com')


class InputGate:
    """Validates controller torques and flow commands; counts every rejection by reason.

    Pure Python (no rclpy) so it is tested on its own; sim_node logs what it returns.
    """

    def __init__(self, max_torque):
        self.max_torque = max_torque
        self.rejected = Counter()  # reason -> count
        self.adjusted = Counter()  # 'torque_saturated', 'flow_clamped' -> count

    def torque(self, frame_id, values):
        """(torque tuple, None) if usable (saturated to max_torque in norm), else (None, why)."""
        if frame_id not in CONTROL_FRAMES:
            return self._reject('wrong_frame', f'frame_id must be one of {CONTROL_FRAMES} '
                                               f'(torque about the COM in stack axes), got '
                                               f'{frame_id!r}')
        if not all(math.isfinite(v) for v in values):
            return self._reject('non_finite_torque', f'non-finite control torque {values}')
        norm = math.sqrt(sum(v * v for v in values))
        if norm > self.max_torque:
            self.adjusted['torque_saturated'] += 1
            scale = self.max_torque / norm
            values = tuple(v * scale for v in values)
        return tuple(values), None

    def flow(self, rate, limits):
        """(rate clamped to the scenario's limits, None) or (None, why) if not finite."""
        if not math.isfinite(rate):
            return self._reject('non_finite_flow', f'non-finite flow-rate command {rate}')
        clamped = limits.clamp(rate)
        if clamped != rate:
            self.adjusted['flow_clamped'] += 1
        return clamped, None

    def _reject(self, reason, message):
        self.rejected[reason] += 1
        return None, message
