"""``refuel resim LOG``: re-run the Simulator on what a log holds and compare every output.

The scenario comes from the log's ``refuel_ros`` metadata record. For a sim_node log the
recorded flow-rate commands and control torques are applied through the same ``Commands``
rules the node used, at the step where the node received them (their log time is the sim time
of that step); for a ``refuel simulate`` log the same integrator settings are re-run. Then each
recorded output message is compared field by field with the one rebuilt from the new run.
"""
import heapq
import math
from dataclasses import dataclass, fields, is_dataclass

import numpy as np

from .commands import Commands
from .simulation import Simulator
from .errors import RefuelError
from .log import BagReader
from .log.bag import RESET_RECORD
from .log import types as msgtypes
from .messages import (
    CLOCK, CONTROL_TORQUE, FLOW_RATE_CMD, THRUSTER_CMD, WHEEL_CMD, MessageBuilder,
    output_topics, sensor_topics, stamp_ns)
from .scenario import parse_scenario
from .sensors.suite import SensorSuite


INPUTS = (CONTROL_TORQUE, FLOW_RATE_CMD, WHEEL_CMD, THRUSTER_CMD)
# the refuel_ros record's numbers: key -> largest value; these must be > 0, the rest >= 0
HIGHEST = {'rate_hz': 1e4, 'rate': 1e6, 'duration': 1e9, 'rtol': 1.0, 'step': 1e9,
           'control_hz': 1e6, 'max_control_torque': math.inf, 'control_timeout_s': math.inf,
           'kp': math.inf, 'kd': math.inf, 'k_null': math.inf}
POSITIVE = ('rate_hz', 'rate', 'duration', 'rtol', 'step', 'control_hz')


class _Record:
    """The log's refuel_ros record: strings a writer put there, read as numbers with a line
    naming the key when one is missing or not a number in range (a hostile or foreign log)."""

    def __init__(self, path, meta):
        self.path, self.meta = path, meta

    def get(self, key, default=None):
        return self.meta.get(key, default)

    def __getitem__(self, key):
        return self.meta[key]

    def number(self, key, default=None):
        text = self.meta.get(key, default)
        try:
            value = float(text)
        except (TypeError, ValueError):
            value = math.nan
        low_ok = value > 0.0 if key in POSITIVE else value >= 0.0
        if not (low_ok and value <= HIGHEST[key]):  # NaN fails both
            shown = 'missing' if text is None else repr(str(text)[:40])
            bound = '(0' if key in POSITIVE else '[0'
            raise RefuelError(f'{self.path}: the refuel_ros record\'s {key} is {shown}, not '
                              f'a number in {bound}, {HIGHEST[key]:g}]; this log cannot be '
                              're-run')
        return value


@dataclass
class TopicDeviation:
    """Largest |recorded − re-simulated| over every numeric field of one topic's messages."""

    topic: str
    compared: int
    max_abs: float
    unmatched: int


def numeric_fields(message):
    """Every number in a (rosbags) message, flattened in field order (strings skipped)."""
    out = []
    if is_dataclass(message):
        for f in fields(message):
            out.extend(numeric_fields(getattr(message, f.name)))
    elif isinstance(message, np.ndarray):
        out.extend(float(v) for v in message.ravel())
    elif isinstance(message, (list, tuple)):
        for item in message:
            out.extend(numeric_fields(item))
    elif isinstance(message, (int, float)) and not isinstance(message, bool):
        out.append(float(message))
    return out


def _relative(topic, suffixes):
    """The node-relative name ('refuel/attitude', '/clock') of a recorded absolute topic."""
    if topic == CLOCK:
        return CLOCK
    return next((s for s in suffixes if topic.endswith('/' + s)), None)


def resimulate(path):
    """Re-run the log at path; returns (list of TopicDeviation, description of the run)."""
    bag = BagReader(path)
    meta = bag.metadata.get('refuel_ros', {})
    if 'scenario' not in meta:
        raise RefuelError(f'{path}: no refuel_ros scenario record in this log; only logs '
                          'written by refuel simulate or by sim_node with record:=DIR can be '
                          'resimulated')
    meta = _Record(path, meta)
    resets = sorted(k for k in bag.metadata if k.startswith(RESET_RECORD))
    if resets:
        first = int(bag.metadata[resets[0]].get('before_t_ns', 0)) / 1e9
        raise RefuelError(f'{path}: refuel/reset was called {len(resets)} time(s) during this '
                          f'recording (first at t = {first:.3f} s), so its time base starts '
                          'again; refuel resim re-runs logs without resets')
    scenario = parse_scenario(meta['scenario'], f'{path} (stored scenario)')
    sim = Simulator(scenario)
    tr = scenario.transfer
    sources = tuple(sim.sample().torques)
    builder = MessageBuilder(msgtypes.message_classes(), scenario.tank_index(tr.source),
                             scenario.tank_index(tr.target), sources, sim.slosh_labels,
                             sim.wheel_names, sim.panel_names)
    suffixes = list(output_topics(sources, bool(sim.slosh_labels), bool(sim.wheel_names),
                                  bool(sim.panel_names)))
    suffixes += list(sensor_topics(scenario.sensors)) + list(INPUTS)
    pending = []  # recorded inputs not yet applied: (t_ns, name, message)
    if meta.get('generator') == 'sim_node':
        steps = _rerun_node(sim, builder, meta, pending, bag)
        what = 'sim_node run, {} recorded inputs re-applied'
    else:
        steps = _rerun_offline(sim, builder, meta)
        what = f'refuel simulate run ({meta.get("integrator", "?")})'
    tally, inputs = _stream(bag, suffixes, steps, pending)
    what = what.format(inputs)
    deviations = [TopicDeviation(name, *tally[name]) for name in sorted(tally)]
    if not any(d.compared for d in deviations):  # 0 over 0 messages is no check at all
        raise RefuelError(f'{path}: no recorded output to compare with the re-run ({what})')
    return deviations, what


def _stream(bag, suffixes, steps, pending):
    """Walk the log and the re-run side by side in time, comparing each recorded output
    with the re-run's message of its step, so memory holds one step, not the run (a
    3-minute flat-out log took 721 MB). Returns ({name: [compared, max_abs, unmatched]},
    inputs seen)."""
    tally, inputs = {}, 0
    now, rebuilt = next(steps)
    for topic, t_ns, data in bag.raw_messages():
        name = _relative(topic, suffixes)  # decoded only where resim uses it
        if name is None:
            continue
        while t_ns > now:  # the inputs read so far belong to steps up to now
            now, rebuilt = next(steps, (float('inf'), {}))
        message = bag.decode(topic, data, t_ns)
        if name in INPUTS:
            pending.append((t_ns, name, message))
            inputs += 1
            continue
        entry = tally.setdefault(name, [0, 0.0, 0])
        expected = rebuilt.get(name) if t_ns == now else None
        got = np.array(numeric_fields(message))
        if expected is None or got.shape != expected.shape:
            entry[2] += 1
            continue
        entry[0] += 1
        entry[1] = max(entry[1], _largest_difference(got, expected))
    return tally, inputs


def _step_messages(builder, sample, sensors=None, sim=None):
    """{name: numbers} of one step's rebuilt messages (and its sensors' readings, as
    sim_node takes them), each through CDR as the recorded ones went."""
    pairs = [(CLOCK, builder.clock(sample.t))] + builder.messages(sample)
    if sensors is not None:
        point = sensors.imu_position
        reading = sensors.read(sample.t, stamp_ns(sample.t),
                               lambda: sim.sensor_truth(point, sample))
        pairs += builder.sensor_messages(reading, sensors)
    return {name: np.array(numeric_fields(m)) for name, m in _through_cdr(pairs)}


def _rerun_node(sim, builder, meta, pending, bag):
    """Yield (t_ns, {name: numbers}) step by step as sim_node ran: before each step, the
    recorded inputs received up to now (pending, filled by the caller) go through the
    node's rules (commands.py)."""
    lockstep = meta.get('lockstep') == 'True'
    dt = 1.0 / meta.number('rate_hz')
    _check_steps(meta.path, bag, dt)
    commands = Commands(sim, meta.number('max_control_torque', 'inf'),
                        meta.number('control_timeout_s', '0'), lockstep, step_s=dt)
    commands.awaiting = stamp_ns(sim.t) if lockstep else None
    sensors = SensorSuite(sim.scenario.sensors)
    while True:
        yield stamp_ns(sim.t), _step_messages(builder, sim.sample(), sensors, sim)
        for _, topic, message in pending:  # in file order within a step, as received
            _apply(commands, topic, message)
        pending.clear()
        commands.before_step()
        sim.step(dt)
        if lockstep:
            commands.awaiting = stamp_ns(sim.t)


def _check_steps(path, bag, dt):
    """The re-run steps to the log's last time: a sim_node log records a dozen messages a
    step, so more steps than messages (and a margin) is not one run's recording but a late
    or stray time (one message at 2**63 - 1 ns would have the re-run step for ever)."""
    steps = bag.span_ns[1] * 1e-9 / dt
    held = sum(bag.counts.values())
    if steps > 2 * held + 1000:
        raise RefuelError(f'{path}: its log times reach {bag.span_ns[1] * 1e-9:.6g} s, '
                          f'{steps:.3g} steps of {dt:g} s, for {held} messages: not one run '
                          'recorded step by step; resim would step through all of them')


def _apply(commands, topic, message):
    """One recorded input through the node's rules (commands.py)."""
    if topic == FLOW_RATE_CMD:
        commands.flow(message.data)
        return
    stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
    if topic == CONTROL_TORQUE:
        commands.torque(message.header.frame_id,
                        (message.vector.x, message.vector.y, message.vector.z), stamp)
    elif topic == WHEEL_CMD:
        commands.wheel_torques(message.name, message.effort, stamp)
    else:
        commands.thrusters(message.name, message.effort, stamp)


def _rerun_offline(sim, builder, meta):
    from .runs import simulate
    step = meta.number('step') if meta.get('step') not in (None, 'None') else None
    loop = {}
    if meta.get('controller') not in (None, 'None'):
        loop = {k: str(meta.get(k)) for k in ('controller', 'actuator', 'feedback')}
        gains = ('kp', 'kd', 'k_null', 'control_hz', 'max_control_torque')
        loop.update({k: meta.number(k) for k in gains})
    run = simulate(sim, meta.number('duration'), meta.number('rate'), step,
                   meta.number('rtol'), lambda done, total: None, loop)
    tr, suite = run.trajectory, SensorSuite(sim.scenario.sensors)
    samples = ((stamp_ns(float(t)), i, None) for i, t in enumerate(tr.t))
    readings = ((stamp_ns(r.t), -1, r) for r in run.readings)
    now, step_out = None, {}
    for ns, i, reading in heapq.merge(samples, readings, key=lambda item: item[0]):
        if ns != now and now is not None:
            yield now, step_out
            step_out = {}
        now = ns
        if reading is None:
            step_out.update(_step_messages(builder, tr.sample(i)))
        else:
            step_out.update({name: np.array(numeric_fields(m)) for name, m in _through_cdr(
                builder.sensor_messages(reading, suite))})
    if now is not None:
        yield now, step_out


def _through_cdr(pairs):
    for topic, message in pairs:
        msgtype = type(message).__msgtype__
        yield topic, msgtypes.deserialize(msgtypes.serialize(message, msgtype), msgtype)


def _largest_difference(got, expected):
    """max |got − expected|, where NaN against a number is an infinite difference (NaN
    compared false in max(), so a log of NaNs passed with 0) and NaN against NaN none."""
    if not got.size:
        return 0.0
    with np.errstate(invalid='ignore', over='ignore'):
        difference = np.abs(got - expected)
    same = (got == expected) | (np.isnan(got) & np.isnan(expected))
    difference[np.isnan(difference)] = np.inf  # one NaN, or inf − inf of opposite signs
    difference[same] = 0.0
    return float(np.max(difference))
