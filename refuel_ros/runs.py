"""Offline runs (no ROS, no argument parsing): the Simulator in chunks for ``refuel simulate``,
``refuel sweep`` and ``refuel resim``; with the scenario's sensors and the example controller in
the loop when asked (``run_loop``).
"""
import math
from dataclasses import dataclass

from .errors import RefuelError


def default_duration(scenario):
    """Nominal transfer time plus 10 % (600 s if nothing flows at the start)."""
    tr = scenario.transfer
    if tr.rate <= 0.0:
        return 600.0
    from .dynamics.stack import transfer_bounds
    return 1.1 * transfer_bounds(scenario)[1] / tr.rate


def duration_for(scenario, asked):
    """The run's duration: asked (--duration), or the default, checked here so that a
    refusal names what the user wrote (transfer.rate), not a --duration nobody gave."""
    if asked is not None:
        return asked
    duration = default_duration(scenario)
    if not duration <= DURATION_MAX:
        raise RefuelError(f'transfer.rate {scenario.transfer.rate:g} kg/s: the default '
                          f'duration (the transfer plus 10 %) would be {duration:.3g} s, more '
                          f'than {DURATION_MAX:g} s; give --duration')
    return duration


DURATION_MAX = 1e9  # s
SAMPLES_MAX = 1_000_000  # output samples of one run (each is a dozen messages in a log)
STEPS_MAX = 100_000_000  # fixed steps of one run (about 40 min here)
RTOL_RANGE = (1e-13, 1e-2)  # below, DOP853 works under round-off; above, it is no answer


VIEW_SAMPLES = 4000  # a default run's samples at most: what a viewer's plots load quickly


def default_rate(duration):
    """The output rate when none is asked: 1 Hz, or for a long run the largest rate of a
    whole-second period with at most VIEW_SAMPLES samples (trmm_100's 5.4 h: 0.2 Hz). A
    viewer's plots load in time proportional to the messages of the plotted topics
    (docs/viewer.md: trmm_100 at 1 Hz, 19 581 samples, took 2 to 3.5 min; at 0.2 Hz 57 s)."""
    if not duration > VIEW_SAMPLES or not math.isfinite(duration):  # check_run refuses those
        return 1.0
    return 1.0 / math.ceil(duration / VIEW_SAMPLES - 1e-9)


def check_run(duration, rate_hz, step, rtol):
    """RefuelError unless the run's settings are finite and the run is of a bounded size."""
    if not 0.0 < duration <= DURATION_MAX:
        raise RefuelError(f'--duration must be in (0, {DURATION_MAX:g}] s, got {duration:g}')
    if not 0.0 < rate_hz or duration * rate_hz > SAMPLES_MAX:
        raise RefuelError(f'--rate {rate_hz:g} for {duration:g} s: need a positive rate and '
                          f'at most {SAMPLES_MAX} samples')
    if step is not None and (not 0.0 < step < math.inf or duration / step > STEPS_MAX):
        raise RefuelError(f'--step {step:g} for {duration:g} s: need a positive step and at '
                          f'most {STEPS_MAX:g} steps')
    if not RTOL_RANGE[0] <= rtol <= RTOL_RANGE[1]:
        raise RefuelError(f'--rtol must be in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}], '
                          f'got {rtol:g}')


def run_simulation(sim, duration, rate_hz, step, rtol, progress):
    """Run sim for duration s; returns the Trajectory. Adaptive: one advance, which tells
    progress as it goes (restarting DOP853 in pieces cost 2 to 8 times the work); fixed
    step: in chunks, which change nothing (each step lands on base + k·dt)."""
    from .dynamics.output import Trajectory
    check_run(duration, rate_hz, step, rtol)
    period = 1.0 / rate_hz
    samples = int(math.floor(duration * rate_hz + 1e-9))  # whole periods, then the rest
    if not step:
        tr = sim.advance(duration, period, rtol=rtol, progress=progress)
        progress(samples, samples)
        return tr
    chunks = min(100, max(1, samples))
    per_chunk = math.ceil(samples / chunks)
    parts = []
    done = 0
    start = sim.t
    rest = duration - samples * period
    tail = rest > 1e-9 * max(1.0, duration)  # the run ends at duration, also between samples
    while done < samples:
        n = min(per_chunk, samples - done)
        part = sim.run_fixed(n * period, step, period)
        parts.append(part if not parts else part.rows(1))
        done += n
        progress(done, samples)
    if tail:
        rest = start + duration - sim.t
        part = sim.run_fixed(rest, step, rest)
        parts.append(part if not parts else part.rows(1))
    return Trajectory.concatenate(parts) if parts else Trajectory.from_samples([sim.sample()])


@dataclass
class Run:
    """An offline run: the Trajectory at the output samples, every sensor reading
    (sensors.suite.Readings) and the control effort (control.effort; None without the loop)."""

    trajectory: object
    readings: list = ()
    effort: object = None
    controlled: bool = False


def simulate(sim, duration, rate_hz, step, rtol, progress, loop=None):
    """The run ``refuel simulate`` (and ``refuel resim``) makes of sim: chunked as
    ``run_simulation`` without sensors or controller, else ``run_loop``. loop: the controller
    settings of cli.loop_settings (empty: none). Returns a Run."""
    from .control.gnc import Gnc
    from .sensors.suite import SensorSuite
    loop = loop or {}
    sensors = SensorSuite(sim.scenario.sensors)
    if not loop and not sensors.present:
        return Run(run_simulation(sim, duration, rate_hz, step, rtol, progress))
    gnc = None
    if loop:
        gnc = Gnc(sim.scenario, loop['actuator'], loop['feedback'], loop['kp'], loop['kd'],
                  loop['k_null'], period=1.0 / loop['control_hz'])
    run = run_loop(sim, duration, rate_hz, step, rtol, progress, sensors, gnc,
                   loop.get('control_hz'), loop.get('max_control_torque', math.inf))
    run.controlled = gnc is not None
    return run


@dataclass(frozen=True)
class LoopGrid:
    """The steps of a closed loop: its period (s), the periods per output sample, the
    periods of the run and the fixed steps per period (0: adaptive)."""

    period: float
    every: int
    steps: int
    substeps: int


def loop_grid(duration, rate_hz, step, control_hz):
    """The LoopGrid of a run of duration s with output at rate_hz, fixed step (None:
    adaptive) and control at control_hz (None: no controller, the period is the output
    period); RefuelError naming the option that does not fit."""
    period = 1.0 / (control_hz or rate_hz)
    every = round(1.0 / rate_hz / period)
    if every < 1 or abs(every * period * rate_hz - 1.0) > 1e-9:
        raise RefuelError(f'--rate {rate_hz:g} Hz: the output period must be a whole number '
                          f'of control periods (--control-hz {1.0 / period:g})')
    steps = int(math.floor(duration / period + 1e-9))
    if steps > STEPS_MAX:
        raise RefuelError(f'--control-hz {1.0 / period:g} for {duration:g} s: at most '
                          f'{STEPS_MAX:g} control periods')
    if step and abs(period / step - round(period / step)) > 1e-9 * max(1.0, period / step):
        raise RefuelError(f'--step {step:g} s must divide the control period {period:g} s '
                          '(1 / --control-hz)')
    if steps < 1:
        raise RefuelError(f'the run\'s {duration:g} s (--duration, or the transfer plus '
                          f'10 %) are shorter than one control period ({period:g} s)')
    return LoopGrid(period, every, steps, round(period / step) if step else 0)


def run_loop(sim, duration, rate_hz, step, rtol, progress, sensors, gnc=None, control_hz=None,
             max_control_torque=math.inf):
    """Run sim for duration s one control period at a time, as sim_node in lockstep with a
    controller answering every step: at each period's start the sensors that are due read
    (sensors, a SensorSuite), the controller (gnc, a control.gnc.Gnc, or None) turns the
    step's measurements into commands, which go through the node's rules (commands.py) and
    are held over the period. Without a controller the period is the output period.

    The output period (1/rate_hz) must be a whole number of control periods (1/control_hz).
    Returns a Run."""
    from .commands import Commands
    from .control.effort import Effort
    from .messages import stamp_ns
    from .simulation import sampling
    check_run(duration, rate_hz, step, rtol)
    grid = loop_grid(duration, rate_hz, step, control_hz if gnc is not None else None)
    period, every, steps, substeps = grid.period, grid.every, grid.steps, grid.substeps
    commands = Commands(sim, max_control_torque, 0.0, lockstep=False, step_s=period)
    effort = Effort()
    samples, readings = ([], [], [], [], []), []
    for k in range(steps + 1):
        if k % every == 0 or k == steps:  # the outputs at once at the end (sampling.py)
            sampling.append(sim, samples, sim.t, sim._state, sim.flow_rate)
        if k == steps:
            break
        reading = sensors.read(sim.t, stamp_ns(sim.t),
                               lambda: sim.sensor_truth(sensors.imu_position, sim.sample()))
        if not reading.empty:
            readings.append(reading)
        if gnc is not None:
            _control(gnc, commands, sim, reading, sensors)
        effort.add_step(sim, period)
        for _ in range(substeps):  # what run_fixed(period, step, period) steps, unsampled
            sim.step(step)
        if not step:
            sim.advance(period, None, rtol=rtol)
        progress(k + 1, steps)
    return Run(sampling.trajectory(sim, *samples), readings, effort)


def _control(gnc, commands, sim, reading, sensors):
    """One controller cycle on sim's state now and this step's readings, its command
    applied. The controller reads what the state's Sample publishes: q normalised as
    ``sampling.sample_of`` does, ω and the wheel speeds as they are."""
    from .messages import stamp_ns
    from .simulation.state import unit
    gnc.observe_truth(unit(sim._state[:4]), sim._state[4:7])
    if sim.wheel_names:
        gnc.observe_wheels(sim.part_state(sim.wheels)[:len(sim.wheel_names)])
    ns = stamp_ns(sim.t)
    t = ns * 1e-9  # the time a controller over topics reads from the stamp
    if gnc.feedback == 'sensors':
        if reading.gyro is not None:
            gnc.observe_imu(t, reading.gyro)
        if reading.attitude is not None:
            gnc.observe_star_tracker(t, reading.attitude, sensors.tracker.covariance)
    command = gnc.command()
    if command.torque is not None:
        commands.torque('stack', command.torque, ns)
    if command.wheels is not None:
        commands.wheel_torques(command.names, command.wheels, ns)
    if command.thrusters is not None:
        commands.thrusters(command.names, command.thrusters, ns)
