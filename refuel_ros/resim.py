"""``refuel resim LOG``: re-run the Simulator on what a log holds and compare every output.

The scenario comes from the log's ``refuel_ros`` metadata record. For a sim_node log the
recorded flow-rate commands and control torques are applied through the same ``Commands``
rules the node used, at the step where the node received them (their log time is the sim time
of that step); for a ``refuel simulate`` log the same integrator settings are re-run. Then each
recorded output message is compared field by field with the one rebuilt from the new run.
"""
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
                             sim.wheel_names)
    recorded = {}
    inputs = []
    suffixes = list(output_topics(sources, bool(sim.slosh_labels), bool(sim.wheel_names)))
    suffixes += list(sensor_topics(scenario.sensors)) + list(INPUTS)
    for topic, t_ns, message in bag.messages():
        name = _relative(topic, suffixes)
        if name in INPUTS:
            inputs.append((t_ns, name, message))
        elif name is not None:
            recorded.setdefault(name, {}).setdefault(t_ns, []).append(message)
    if meta.get('generator') == 'sim_node':
        rebuilt = _rerun_node(sim, builder, meta, inputs, recorded)
        what = f'sim_node run, {len(inputs)} recorded inputs re-applied'
    else:
        rebuilt = _rerun_offline(sim, builder, meta)
        what = f'refuel simulate run ({meta.get("integrator", "?")})'
    return [_compare(name, recorded[name], rebuilt.get(name, {})) for name in sorted(recorded)], \
        what


def _collect(builder, sample, rebuilt, sensors=None, sim=None):
    """Rebuild one step's messages (and its sensors' readings, as sim_node takes them)."""
    ns = stamp_ns(sample.t)
    _collect_messages([(CLOCK, builder.clock(sample.t))] + builder.messages(sample), ns,
                      rebuilt)
    if sensors is not None:
        point = sensors.imu_position
        reading = sensors.read(sample.t, ns, lambda: sim.sensor_truth(point, sample))
        _collect_messages(builder.sensor_messages(reading, sensors), ns, rebuilt)


def _collect_messages(pairs, ns, rebuilt):
    """Serialize-and-decode the rebuilt messages so both sides went through CDR."""
    for topic, message in pairs:
        msgtype = type(message).__msgtype__
        copy = msgtypes.deserialize(msgtypes.serialize(message, msgtype), msgtype)
        rebuilt.setdefault(topic, {})[ns] = copy


def _rerun_node(sim, builder, meta, inputs, recorded):
    lockstep = meta.get('lockstep') == 'True'
    dt = 1.0 / float(meta['rate_hz'])
    commands = Commands(sim, float(meta.get('max_control_torque', 'inf')),
                        float(meta.get('control_timeout_s', '0')), lockstep, step_s=dt)
    last = max(max(by_time) for by_time in recorded.values())
    rebuilt = {}
    pending = sorted(inputs, key=lambda item: item[0])  # stable: file order within a step
    k = 0
    commands.awaiting = stamp_ns(sim.t) if lockstep else None
    sensors = SensorSuite(sim.scenario.sensors)
    while True:
        now = stamp_ns(sim.t)
        _collect(builder, sim.sample(), rebuilt, sensors, sim)
        if now >= last:
            break
        while k < len(pending) and pending[k][0] <= now:
            _, topic, message = pending[k]
            _apply(commands, topic, message)
            k += 1
        commands.before_step()
        sim.step(dt)
        if lockstep:
            commands.awaiting = stamp_ns(sim.t)
    return rebuilt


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
    step = float(meta['step']) if meta.get('step') not in (None, 'None') else None
    loop = {}
    if meta.get('controller') not in (None, 'None'):
        loop = {'controller': meta['controller'], 'actuator': meta['actuator'],
                'feedback': meta['feedback']}
        gains = ('kp', 'kd', 'k_null', 'control_hz', 'max_control_torque')
        loop.update({k: float(meta[k]) for k in gains})
    run = simulate(sim, float(meta['duration']), float(meta['rate']), step,
                   float(meta['rtol']), lambda done, total: None, loop)
    rebuilt = {}
    tr = run.trajectory
    for i in range(len(tr)):
        _collect(builder, tr.sample(i), rebuilt)
    suite = SensorSuite(sim.scenario.sensors)
    for reading in run.readings:
        _collect_messages(builder.sensor_messages(reading, suite), stamp_ns(reading.t), rebuilt)
    return rebuilt


def _compare(topic, recorded, rebuilt):
    worst, compared, unmatched = 0.0, 0, 0
    for t_ns, messages in recorded.items():
        if t_ns not in rebuilt:
            unmatched += len(messages)
            continue
        expected = np.array(numeric_fields(rebuilt[t_ns]))
        for message in messages:
            got = np.array(numeric_fields(message))
            if got.shape != expected.shape:
                unmatched += 1
                continue
            worst = max(worst, float(np.max(np.abs(got - expected))) if got.size else 0.0)
            compared += 1
    return TopicDeviation(topic, compared, worst, unmatched)
