"""The ``refuel`` command: list scenarios, simulate offline into a log, inspect logs."""
import argparse
import os
import signal
import sys
import time

import numpy as np

from .simulation import RTOL
from .errors import RefuelError
from .dependencies import missing
from .control.gnc import ACTUATORS, FEEDBACKS, PD_DEFAULTS
from .progress import Progress
from .run_summary import summary
from .runs import check_run, default_rate, duration_for, simulate
from .study.sweep import BATCH_RUNS

DEFAULT_RATE_HZ = 1.0
WORKERS_MAX = 1024
BATCH_MAX = 100_000


GAIN_MAX = 1e9  # as pd_controller's parameters: beyond, every torque overflows or saturates
CONTROLLER_DEFAULTS = {'actuator': 'torque', 'feedback': 'truth', 'kp': PD_DEFAULTS['kp'],
                       'kd': PD_DEFAULTS['kd'], 'k_null': PD_DEFAULTS['k_null'],
                       'control_hz': 10.0, 'max_control_torque': 10.0}


def loop_settings(args):
    """The controller options of ``refuel simulate`` (stored in the log for ``refuel resim``)."""
    for name in ('kp', 'kd', 'k_null', 'control_hz', 'max_control_torque'):
        value = getattr(args, name)
        positive = value > 0.0 if name == 'control_hz' else value >= 0.0
        if not (np.isfinite(value) and positive and value <= GAIN_MAX):
            raise RefuelError(f'--{name.replace("_", "-")} must be a number in [0, '
                              f'{GAIN_MAX:g}] (> 0 for --control-hz), got {value:g}')
    return {'controller': args.controller, 'actuator': args.actuator,
            'feedback': args.feedback, 'kp': args.kp, 'kd': args.kd, 'k_null': args.k_null,
            'control_hz': args.control_hz, 'max_control_torque': args.max_control_torque}


def cmd_scenarios(args):
    from .scenario import builtin_names, load_scenario
    for name in builtin_names():
        print(f'{name:18s} {load_scenario(name).description}')
    return 0


def cmd_scenario_schema(args):
    from .scenario.schema import schema_text
    sys.stdout.write(schema_text())
    return 0


def cmd_scenario_check(args):
    """Load as a run does (the same messages); say what was read."""
    from .scenario import load_scenario
    sc = load_scenario(args.file)
    parts = [f'{len(sc.bodies)} bodies', f'{len(sc.tanks)} tanks',
             f'transfer {sc.transfer.source} -> {sc.transfer.target} at '
             f'{sc.transfer.rate:g} kg/s', 'in orbit' if sc.orbit else 'no orbit']
    parts += [f'{len(sc.wheels)} wheels'] if sc.wheels else []
    parts += [f'{len(sc.rcs)} RCS thrusters'] if sc.rcs else []
    hinged = sum(p.hinge is not None for b in sc.bodies for p in b.panels)
    parts += [f'{hinged} hinged panels'] if hinged else []
    print(f'{sc.source}: valid: {sc.name} ({", ".join(parts)})')
    return 0


def cmd_simulate(args):
    from .simulation import Simulator
    from .scenario import load_scenario
    scenario = load_scenario(args.scenario)
    if args.out and os.path.lexists(args.out):  # before the run, not after it
        raise RefuelError(f'{args.out}: already exists; choose a new log directory')
    duration = duration_for(scenario, args.duration)
    chosen = args.rate is None
    if chosen:
        args.rate = default_rate(duration)
    check_run(duration, args.rate, args.step, args.rtol)
    if chosen and args.rate != DEFAULT_RATE_HZ:
        print(f'rate          {args.rate:g} Hz: the default for a run of {duration:g} s '
              '(at most 4000 samples; --rate to choose)')
    if args.step:
        from .actuators.wheels import step_problem
        from .dynamics.stack import hinge_step_problem, slosh_step_problem
        for problem in (slosh_step_problem(scenario, args.step),
                        hinge_step_problem(scenario, args.step),
                        step_problem(scenario.wheels, args.step)):
            if problem:
                print(f'refuel: warning: {problem} (--step)', file=sys.stderr)
    if args.controller and args.actuator == 'thrusters':
        from .actuators.thrusters import step_problem
        problem = step_problem(scenario.rcs, 1.0 / args.control_hz)
        if problem:
            print(f'refuel: warning: {problem} (lower --control-hz)', file=sys.stderr)
    sim = Simulator(scenario)
    loop = _loop(args)
    progress = Progress('simulating')
    start = time.monotonic()
    run = simulate(sim, duration, args.rate, args.step, args.rtol, progress, loop)
    tr = run.trajectory
    wall = time.monotonic() - start
    progress.close()
    print(summary(scenario, sim, tr, wall, run))
    if args.out:
        from .log import write_trajectory
        progress = Progress('writing log')
        integrator = f'RK4 dt={args.step}' if args.step else f'DOP853 rtol={args.rtol}'
        count = write_trajectory(args.out, tr, scenario, progress=progress, events=sim.events,
                                 readings=run.readings, generator='refuel simulate',
                                 integrator=integrator, duration=duration, rate=args.rate,
                                 step=args.step, rtol=args.rtol, **loop)
        progress.close()
        from .layout_files import beside_log
        layout = beside_log(args.out, scenario, tr.torques)
        print(f'log           {args.out} ({count} messages, {len(tr)} samples); '
              f'viewer layout {layout.name}')
    return 0


def cmd_layout(args):
    from .layout_files import write_layout
    write_layout(args.source, args.out)
    return 0


def cmd_sweep(args):
    from .scenario import load_scenario
    from .study.command import sweep_command
    from .study.execute import Settings
    if args.workers is not None and not 1 <= args.workers <= WORKERS_MAX:
        raise RefuelError(f'--workers must be in [1, {WORKERS_MAX}], got {args.workers}')
    if not 1 <= args.batch <= BATCH_MAX:
        raise RefuelError(f'--batch must be in [1, {BATCH_MAX}], got {args.batch}')
    if args.samples < 0:
        raise RefuelError(f'--samples must be >= 0, got {args.samples}')
    if not args.out:
        raise RefuelError('--out: give a directory for the sweep')
    if args.scheduler is not None and not args.scheduler.strip():
        raise RefuelError('--scheduler: give an address, e.g. tcp://10.0.0.5:8786')
    if args.scheduler and args.workers is not None:
        raise RefuelError('--workers is for local processes; with --scheduler the '
                          'cluster\'s workers run the sweep')
    logs = os.path.abspath(os.path.join(args.out, 'logs')) if args.logs else None
    settings = Settings(duration=args.duration, rate_hz=args.rate, step=args.step,
                        rtol=args.rtol, loop=_loop(args), baseline=args.baseline, logs=logs)
    return sweep_command(load_scenario(args.scenario), args.out, args.set, args.vary,
                         args.samples, args.seed, settings, args.workers, args.scheduler,
                         args.batch)


def _loop(args):
    """The controller settings of --controller pd, or {}; controller options without it are
    refused rather than ignored."""
    if args.controller:
        return loop_settings(args)
    given = [f'--{k.replace("_", "-")}' for k, v in CONTROLLER_DEFAULTS.items()
             if getattr(args, k) != v]
    if given:
        raise RefuelError(f'{", ".join(given)}: controller options, for --controller pd')
    return {}


def cmd_resim(args):
    from .resim import resimulate
    deviations, what = resimulate(args.log)
    print(f'resimulated {args.log}: {what}')
    print(f'{"topic":32s} {"messages":>9s} {"max |deviation|":>16s} {"unmatched":>9s}')
    for d in deviations:
        print(f'{d.topic:32s} {d.compared:9d} {d.max_abs:16.3e} {d.unmatched:9d}')
    worst = max((d.max_abs for d in deviations), default=0.0)
    print(f'largest deviation {worst:.3e} over {sum(d.compared for d in deviations)} messages')
    return 0


def cmd_plot(args):
    from .analysis.arrays import load_log
    from .analysis.plots import render, run_figures
    import numpy as np
    out = args.out or str(_log_dir(args.log) / 'plots')
    with np.errstate(all='ignore'):  # a log's inf and 1e308 are drawn as gaps (plots.tidy)
        figures = run_figures(load_log(args.log))
    if not figures:
        raise RefuelError(f'{args.log}: no topic this command draws (attitude, rates, mass '
                          'properties, transfer, torques); nothing written')
    for path in render(figures, out):
        print(path)
    return 0


def cmd_compare(args):
    from .analysis.arrays import load_log
    from .analysis.plots import rates, compare_figures, differences, overlap, render
    a, b = load_log(args.log_a), load_log(args.log_b)
    if rates(a) is None or rates(b) is None:
        raise RefuelError('the logs have no refuel/euler_321 or refuel/angular_velocity '
                          'to compare')
    window = overlap(a, b)
    if window is None:
        raise RefuelError('the logs cover no common sim time: nothing to compare')
    ta, tb = rates(a)[0], rates(b)[0]
    print(f'compared over t = {window[0]:g} to {window[1]:g} s, the sim time both logs '
          f'cover (A: {ta[0]:g} to {ta[-1]:g} s, B: {tb[0]:g} to {tb[-1]:g} s); B − A on A\'s '
          'samples, B interpolated')
    print(f'{"topic":28s} {"samples":>8s} {"largest |B − A|":>16s} {"unit":6s} axis   at t (s)')
    import numpy as np
    with np.errstate(all='ignore'):  # inf − inf, 1e308²: a NaN or inf, said as such
        for d in differences(a, b):
            axis, value, t = d.largest()
            print(f'{d.topic:28s} {len(d.ta):8d} {value:16.3e} {d.unit:6s} {axis:6s} {t:g}')
        figures = compare_figures(a, b, _log_dir(args.log_a).name,
                                  _log_dir(args.log_b).name) if args.out else []
    if args.out:
        for path in render(figures, args.out):
            print(path)
    return 0


def cmd_export(args):
    from .analysis.arrays import load_log
    from .analysis.export import export_csv
    arrays = load_log(args.log)
    if not arrays:  # before the directory is made
        raise RefuelError(f'{args.log}: no topic of a type this command exports; nothing '
                          'written')
    try:
        paths = export_csv(arrays, args.csv)
    except OSError as exc:
        raise RefuelError(f'{args.csv}: cannot write CSV files there: '
                          f'{exc.strerror or exc}') from None
    for path in paths:
        print(path)
    return 0


def _yaml_string(text):
    """A -p value rcl reads as this very string (it parses values as YAML: 2024 would be an
    integer, yes a boolean); a JSON string is a YAML double-quoted string."""
    import json
    return json.dumps(str(text))


def _log_dir(log):
    from pathlib import Path
    path = Path(log)
    return path if path.is_dir() else path.parent


def cmd_record(args):
    from .ros.recorder_node import main as recorder_main
    ros_args = ['-p', f'output:={_yaml_string(args.out)}']
    if args.topics:
        ros_args += ['-p', f'topics:=[{",".join(args.topics)}]']
    if args.all:
        ros_args += ['-p', 'all_topics:=true']
    return recorder_main(['refuel', '--ros-args', *ros_args, *args.ros_args])


def cmd_replay(args):
    from .ros.replay_node import main as replay_main
    ros_args = ['-p', f'log:={_yaml_string(args.log)}', '-p', f'rate:={float(args.rate)}']
    if args.loop:
        ros_args += ['-p', 'loop:=true']
    return replay_main(['refuel', '--ros-args', *ros_args, *args.ros_args])


def cmd_repair(args):
    from .log.repair import describe, repair
    print(describe(repair(args.log), args.log))
    return 0


def cmd_info(args):
    from .log import BagReader
    bag = BagReader(args.log)
    run = bag.metadata.get('refuel_ros', {})
    print(f'log       {bag.mcap_path}')
    origin = ', '.join(str(run[k]) for k in ('generator', 'integrator') if run.get(k))
    if run.get('scenario_name'):
        print(f'scenario  {run["scenario_name"]}' + (f'  ({origin})' if origin else ''))
    elif origin:
        print(f'written   by {origin} (no scenario: live topics as received)')
    for topic, msgtype in sorted(bag.topics.items()):
        print(f'{bag.counts.get(topic, 0):8d}  {topic}  [{msgtype}]')
    return 0


def _controller_options(parser):
    loop = parser.add_argument_group('the example controller in the loop (in process, no ROS)')
    loop.add_argument('--controller', choices=('pd',), help='close the loop with the PD '
                      'attitude controller of pd_controller')
    loop.add_argument('--actuator', choices=ACTUATORS, default='torque',
                      help='torque: the ideal control torque; wheels: the reaction wheels '
                      '(default: %(default)s)')
    loop.add_argument('--feedback', choices=FEEDBACKS, default='truth',
                      help='truth: the true state; sensors: IMU and star tracker through the '
                      'MEKF (default: %(default)s)')
    loop.add_argument('--kp', type=float, default=PD_DEFAULTS['kp'],
                      help='N m per rad (default: %(default)s)')
    loop.add_argument('--kd', type=float, default=PD_DEFAULTS['kd'],
                      help='N m per rad/s (default: %(default)s)')
    loop.add_argument('--k-null', type=float, default=PD_DEFAULTS['k_null'],
                      help='wheel null-space momentum gain, 1/s (default: %(default)s)')
    loop.add_argument('--control-hz', type=float, default=CONTROLLER_DEFAULTS['control_hz'],
                      help='control cycles per sim second; --rate must divide it '
                      '(default: %(default)s)')
    loop.add_argument('--max-control-torque', type=float,
                      default=CONTROLLER_DEFAULTS['max_control_torque'],
                      help='torque norm limit, N m, as sim_node\'s parameter '
                      '(default: %(default)s)')


def build_parser():
    parser = argparse.ArgumentParser(prog='refuel', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    sub.add_parser('scenarios', help='list the built-in scenarios').set_defaults(fn=cmd_scenarios)
    scenario = sub.add_parser('scenario', help='the scenario format: its JSON Schema, checks')
    scenario = scenario.add_subparsers(dest='scenario_command', required=True)
    scenario.add_parser('schema', help='print the JSON Schema of scenario files (for editors)'
                        ).set_defaults(fn=cmd_scenario_schema)
    check = scenario.add_parser('check', help='validate a scenario file as a run would')
    check.add_argument('file', help='scenario YAML file or built-in name')
    check.set_defaults(fn=cmd_scenario_check)
    sim = sub.add_parser('simulate', help='run a scenario offline (no ROS) and write a log')
    sim.add_argument('scenario', nargs='?', default=None,
                     help='built-in name or path to a .yaml file (default: oe_astro_nextsat)')
    sim.add_argument('--duration', type=float, help='sim seconds (default: transfer + 10 %%)')
    sim.add_argument('--rate', type=float,
                     help='output samples per sim second (default: 1, or for a run of over '
                     '4000 s the rate of at most 4000 samples)')
    sim.add_argument('--step', type=float,
                     help='fixed RK4 step in s (default: adaptive DOP853 with event location)')
    sim.add_argument('--rtol', type=float, default=RTOL, help='DOP853 relative tolerance')
    sim.add_argument('--out', help='log directory to create (rosbag2 MCAP)')
    _controller_options(sim)
    sim.set_defaults(fn=cmd_simulate)
    sweep = sub.add_parser('sweep', help='run a scenario for many values: a cartesian '
                           'product, a Monte Carlo; summary.csv and summary.md')
    sweep.add_argument('scenario', help='built-in name or path to a .yaml file')
    sweep.add_argument('--out', required=True, help='directory for summary.csv, summary.md '
                       '(and logs/ with --logs)')
    sweep.add_argument('--set', action='append', default=[], metavar='KEY=V1,V2,...',
                       help='dotted key of the scenario file and its values, e.g. '
                       'transfer.rate=0.5,1 (repeatable: the cartesian product)')
    sweep.add_argument('--vary', action='append', default=[],
                       metavar='KEY=normal(MEAN,STD)|uniform(LOW,HIGH)',
                       help='a numeric key drawn for each Monte Carlo sample, e.g. '
                       'attitude.angular_velocity.1=normal(0.01,0.001) (repeatable)')
    sweep.add_argument('--samples', type=int, default=0, help='Monte Carlo samples')
    sweep.add_argument('--seed', type=int, default=0, help='Monte Carlo seed (default: 0)')
    sweep.add_argument('--baseline', action='store_true',
                       help='pair each run with the same run without transfer')
    sweep.add_argument('--duration', type=float, help='sim seconds (default: each run\'s '
                       'transfer + 10 %%)')
    sweep.add_argument('--rate', type=float, default=DEFAULT_RATE_HZ, help='output samples/s')
    sweep.add_argument('--step', type=float, help='fixed RK4 step in s (runs without a '
                       'controller then go one at a time)')
    sweep.add_argument('--rtol', type=float, default=RTOL, help='DOP853 relative tolerance')
    sweep.add_argument('--workers', type=int,
                       help='local worker processes (default: the cores)')
    sweep.add_argument('--scheduler', metavar='ADDRESS',
                       help='a dask.distributed scheduler, e.g. tcp://10.0.0.5:8786')
    sweep.add_argument('--batch', type=int, default=BATCH_RUNS,
                       help='runs integrated together (default: %(default)s)')
    sweep.add_argument('--logs', action='store_true', help='one log per run in OUT/logs')
    _controller_options(sweep)
    sweep.set_defaults(fn=cmd_sweep)
    resim = sub.add_parser('resim', help='re-run a log\'s scenario and inputs, report deviations')
    resim.add_argument('log', help='log directory or .mcap file')
    resim.set_defaults(fn=cmd_resim)
    plot = sub.add_parser('plot', help='PNG figures of a log (orientation, rates, torques, ...)')
    plot.add_argument('log', help='log directory or .mcap file')
    plot.add_argument('--out', help='directory for the PNG files (default: LOG/plots)')
    plot.set_defaults(fn=cmd_plot)
    compare = sub.add_parser('compare', help='the largest differences B − A of two logs, per '
                             'topic (and their figures with --out)')
    compare.add_argument('log_a')
    compare.add_argument('log_b')
    compare.add_argument('--out', help='also draw the differences as PNG files in this '
                         'directory (default: numbers only)')
    compare.set_defaults(fn=cmd_compare)
    export = sub.add_parser('export', help='one CSV file per topic')
    export.add_argument('log')
    export.add_argument('--csv', required=True, help='directory for the CSV files')
    export.set_defaults(fn=cmd_export)
    record = sub.add_parser('record', help='record live topics to a log (runs recorder_node)')
    record.add_argument('out', help='log directory to create')
    record.add_argument('topics', nargs='*', help='topics (default: refuel/*, /clock, '
                        '/diagnostics)')
    record.add_argument('--all', action='store_true', help='record every topic')
    record.add_argument('--ros-args', dest='ros_args', nargs=argparse.REMAINDER, default=[])
    record.set_defaults(fn=cmd_record)
    replay = sub.add_parser('replay', help='publish a log with its timing (runs replay_node)')
    replay.add_argument('log')
    replay.add_argument('--rate', type=float, default=1.0, help='speed factor')
    replay.add_argument('--loop', action='store_true')
    replay.add_argument('--ros-args', dest='ros_args', nargs=argparse.REMAINDER, default=[])
    replay.set_defaults(fn=cmd_replay)
    log = sub.add_parser('log', help='log maintenance')
    log = log.add_subparsers(dest='log_command', required=True)
    repair_cmd = log.add_parser('repair', help='rebuild a log whose writer was killed')
    repair_cmd.add_argument('log', help='log directory')
    repair_cmd.set_defaults(fn=cmd_repair)
    view = sub.add_parser('layout', help='a Foxglove / Lichtblick layout for a scenario or '
                          'a log (camera, panels and tabs fitted to it)')
    view.add_argument('source', nargs='?', default='oe_astro_nextsat',
                      help='built-in name, scenario file or log directory (default: '
                      'oe_astro_nextsat)')
    view.add_argument('--out', help='file to create (default: standard output)')
    view.set_defaults(fn=cmd_layout)
    info = sub.add_parser('info', help='topics and message counts of a log')
    info.add_argument('log', help='log directory or .mcap file')
    info.set_defaults(fn=cmd_info)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    if getattr(args, 'scenario', 1) is None:
        from .scenario import DEFAULT_SCENARIO
        args.scenario = DEFAULT_SCENARIO
    try:
        return args.fn(args)
    except RefuelError as exc:
        print(f'refuel: error: {exc.one_line()}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('refuel: interrupted', file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:  # an optional part (plots, Dask) or a broken install
        line = missing(exc, 'refuel')
        if line is None:
            raise
        print(line, file=sys.stderr)
        return 2
    except BrokenPipeError:  # `refuel info LOG | head`: the reader left, nothing to report
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    finally:
        if argv is None:  # the program itself: its work is done, and a Ctrl-C while the
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # interpreter exits killed it (-2)


if __name__ == '__main__':
    sys.exit(main())
