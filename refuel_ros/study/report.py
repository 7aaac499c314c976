"""``make study``: docs/study.md and its figures, regenerated from scratch with ``refuel sweep``.

    python -m refuel_ros.study.report [--out docs] [--quick] [--workers N] [--work DIR]

Every number of the document comes from the sweeps' summary.csv files and every figure from
their logs (``--logs``, read back with analysis.arrays), so the study is what a user of the
tool would get. --quick runs a reduced version (two cases, short runs, few samples) for the
test suite; its document says so at the top.
"""
import argparse
import contextlib
import csv
import io
import math
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.arrays import find, load_log
from ..analysis.plots import Figure, Panel, Series, render
from ..control.gnc import PD_DEFAULTS
from ..dynamics.stack import mass_model
from ..runs import default_duration
from ..scenario import load_scenario
from .cases import MISSION_CASES, torque_free, variant
from .command import sweep_command
from .execute import Settings
from .metrics import attitude_angle, rms

TITLES = {'oe_astro_nextsat': 'Orbital Express: ASTRO refuels NextSat',
          'trmm_100': 'TRMM refuelled to 100 %', 'trmm_85': 'TRMM refuelled to 85 %',
          'trmm_70': 'TRMM refuelled to 70 %', 'trmm_55': 'TRMM refuelled to 55 %',
          'centaur_0p5': 'Centaur-class stage at 0.5 kg/s', 'centaur_1': 'Centaur at 1 kg/s',
          'centaur_2p5': 'Centaur at 2.5 kg/s', 'centaur_10': 'Centaur at 10 kg/s'}
# The Monte Carlo over the values the scenario files tag [U] (unconfirmed) or [P] (proposed)
MC_CASE = 'oe_astro_nextsat'
MC_VARY = (('bodies.0.mass', 'normal(700,35)', 'ASTRO dry mass, kg [P]: 5 %'),
           ('bodies.1.mass', 'normal(200,10)', 'NextSat dry mass, kg [P]: 5 %'),
           ('bodies.0.shape.size.0', 'uniform(1.6,2.0)', 'ASTRO length along x, m [P]'),
           ('orbit.altitude', 'uniform(470e3,510e3)', 'altitude, m [U]'),
           ('attitude.angular_velocity.1', 'normal(0.01,0.002)', 'initial ω_y, rad/s [P]'),
           ('attitude.angular_velocity.2', 'normal(0.005,0.001)', 'initial ω_z, rad/s [P]'),
           ('transfer.rate', 'uniform(0.005,0.02)', 'flow rate, kg/s [P]'),
           ('environment.drag.cd', 'normal(2.2,0.1)', 'drag coefficient [P]'))
FLOW_CASE, FLOW_RATES = 'centaur_10', (0.5, 1.0, 2.5, 5.0, 10.0)
EFFORT_CASES = ('oe_astro_nextsat', 'trmm_85', 'centaur_10')


@dataclass(frozen=True)
class Size:
    """How much of the study runs (the full one, or --quick's)."""

    cases: tuple = MISSION_CASES
    duration: float = None  # None: each run's transfer + 10 %
    rates: tuple = FLOW_RATES
    mc_samples: int = 64
    mc_free_samples: int = 1024
    effort_cases: tuple = EFFORT_CASES
    effort_duration: float = None
    quick: bool = False


QUICK = Size(cases=('oe_astro_nextsat', 'centaur_10'), duration=60.0, rates=(2.5, 10.0),
             mc_samples=4, mc_free_samples=16, effort_cases=('oe_astro_nextsat',),
             effort_duration=30.0, quick=True)


class Study:
    """The runs of the study (sweeps into a work directory) and the document's lines."""

    def __init__(self, out, work, size, workers):
        self.out, self.work, self.size, self.workers = Path(out), Path(work), size, workers
        self.figures = self.out / 'study'
        self.lines = []

    def sweep(self, tag, scenario, sets=(), varies=(), samples=0, **settings):
        """Rows of `refuel sweep` (dicts of summary.csv) and its directory."""
        out = self.work / tag
        shutil.rmtree(out, ignore_errors=True)
        settings.setdefault('duration', self.size.duration)
        if settings.get('logs'):
            settings['logs'] = str(out / 'logs')
        with contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(io.StringIO()):
            status = sweep_command(scenario, out, sets, varies, samples, seed=2026,
                                   settings=Settings(**settings), workers=self.workers)
        if status != 0:
            raise RuntimeError(f'the sweep {tag} ended with status {status}')
        with open(out / 'summary.csv', newline='') as f:
            return list(csv.DictReader(f)), out

    def add(self, *lines):
        self.lines.extend(lines)

    def figure(self, figure):
        """Render figure into docs/study/ and link it."""
        path = render([figure], self.figures)[0]
        self.add(f'![{figure.title}](study/{path.name})', '')


def number(row, key):
    value = row.get(key, '')
    return float(value) if value not in ('', None) else math.nan


def inertia_ends(scenario, moved):
    """(I_C at the first fill, I_C after moved kg went from donor to receiver), from the
    scenario's mass model alone."""
    model = mass_model(scenario)
    fuel = np.array([t.fuel for t in scenario.tanks])
    tr = scenario.transfer
    start = model.properties(fuel).inertia
    fuel[scenario.tank_index(tr.source)] -= moved
    fuel[scenario.tank_index(tr.target)] += moved
    return start, model.properties(fuel).inertia


def reversed_flow(scenario):
    """The same stack after its transfer, flowing the same amount back (light to heavy where
    the thesis case flows heavy to light)."""
    def edit(data):
        tr = data['transfer']
        tanks = {t['name']: t for t in data['tanks']}
        amount = tr.get('amount') or tanks[tr['from']]['fuel']
        tanks[tr['from']]['fuel'] -= amount
        tanks[tr['to']]['fuel'] += amount
        tr['from'], tr['to'] = tr['to'], tr['from']
    return variant(scenario, 'reversed', edit)


# ----------------------------------------------------------------------------- sections

def introduction(study):
    s = study.size
    study.add('# The seed study, redone with refuel_ros', '')
    if s.quick:
        study.add('> **Reduced run (--quick)**: two cases, 60 s runs, few samples. The numbers '
                  'below show that the pipeline works, not the study; `make study` runs it '
                  'whole.', '')
    study.add(
        'Generated by `make study` (`python -m refuel_ros.study.report`): every table and '
        'figure below comes from `refuel sweep` runs made by that command, their summary.csv '
        'and their logs. Nothing here is typed in by hand but the prose between the numbers; '
        'sentences that depend on a result are written from it.', '',
        '**Method.** Each mission case runs as its scenario file says (the mission '
        'environment: gravity gradient, drag, solar pressure, in its orbit; DOP853 at rtol '
        '1e-11; 1 sample/s; the transfer plus 10 %), paired with its *baseline*, the same run '
        'with the flow set to 0 (`--baseline`). The *torque-free* case is the thesis\'s: no '
        'orbit and no environment, the same initial rates. Frames: ω and torques in stack '
        'axes (x along the docking axis, donor at −x), I about the COM in stack axes, the '
        'attitude of the stack w.r.t. LVLH. Units SI.', '')


def mission_section(study, name):
    scenario = load_scenario(name)
    rows, out = study.sweep(f'case_{name}', scenario, baseline=True, logs=True)
    free, _ = study.sweep(f'free_{name}', torque_free(scenario), baseline=True)
    row, free_row = rows[0], free[0]
    start, end = inertia_ends(scenario, number(free_row, 'transferred_kg'))
    study.add(f'## {TITLES.get(name, name)} (`{name}`)', '', scenario.description, '')
    parameter_table(study, scenario, row, start, end)
    with_tr = load_log(out / 'logs' / 'run_000000')
    without = load_log(out / 'logs' / 'run_000000_baseline')
    case_figures(study, name, with_tr, without)
    baseline = baseline_values(without)
    results_table(study, row, free_row, baseline, start, end)
    findings(study, row, free_row, baseline, start, end, with_tr)


def parameter_table(study, scenario, row, start, end):
    tr = scenario.transfer
    study.add('| parameter | value |', '|---|---|')
    for b in scenario.bodies:
        study.add(f'| body `{b.name}` | {b.mass:g} kg dry, {b.shape.kind} '
                  f'{_shape(b.shape)}, centre at x = {b.position[0]:g} m |')
    for t in scenario.tanks:
        study.add(f'| tank `{t.name}` (in `{t.body}`) | {t.fuel:g} of {t.capacity:g} kg |')
    study.add(f'| transfer | {tr.source} → {tr.target}, {tr.rate:g} kg/s, '
              f'{number(row, "transferred_kg"):g} kg moved |')
    if scenario.orbit is not None:
        o = scenario.orbit
        study.add(f'| orbit | a = {o.semi_major_axis / 1e3:.1f} km, i = '
                  f'{math.degrees(o.inclination):.1f}° |')
    w = scenario.attitude.angular_velocity
    study.add(f'| initial ω | ({w[0]:g}, {w[1]:g}, {w[2]:g}) rad/s |',
              f'| environment | {", ".join(scenario.environment.enabled()) or "none"} |',
              f'| I_C(0) diagonal | {_diag(start)} kg·m² |',
              f'| I_C(T) diagonal | {_diag(end)} kg·m² |',
              f'| duration | {number(row, "duration_s"):g} s |', '')


def _shape(shape):
    if shape.kind == 'box':
        return '×'.join(f'{v:g}' for v in shape.size) + ' m'
    if shape.kind == 'cylinder':
        return f'r {shape.radius:g} m, length {shape.length:g} m'
    return f'r {shape.radius:g} m'


def _diag(inertia):
    return ', '.join(f'{inertia[k, k]:.6g}' for k in range(3))


def case_figures(study, name, with_tr, without):
    wa, wb = _rates(with_tr), _rates(without)
    t = wa[0]
    n = min(len(t), len(wb[0]))
    study.figure(Figure(f'{name}_response', f'{name}: angular velocity (stack axes), with and '
                        'without transfer', [
                            Panel(f'ω{axis} (rad/s)', [
                                Series('with transfer', t, wa[1][:, k]),
                                Series('without', wb[0], wb[1][:, k])])
                            for k, axis in enumerate('xyz')]))
    qa, qb = _quaternions(with_tr), _quaternions(without)
    angle = np.degrees(attitude_angle(qa[1][:n], qb[1][:n]))
    study.figure(Figure(f'{name}_difference', f'{name}: with minus without transfer', [
        Panel(f'Δω{axis} (rad/s)', [Series(f'Δω{axis}', t[:n], wa[1][:n, k] - wb[1][:n, k])])
        for k, axis in enumerate('xyz')] + [
        Panel('attitude difference (deg)', [Series('angle', t[:n], angle)])]))
    series = []
    for topic, arrays in sorted(with_tr.items()):
        source = topic.rsplit('/', 1)[-1]
        if 'refuel/torque/' not in topic or source in ('total', 'control'):
            continue
        magnitude = np.linalg.norm(arrays.fields['torque'], axis=1)
        if magnitude.max() > 0.0:  # zero (SRP in eclipse, no flow) is left out of a log axis
            series.append(Series(source, arrays.t, np.where(magnitude > 0.0, magnitude,
                                                            np.nan)))
    values = np.concatenate([s.y[np.isfinite(s.y)] for s in series])
    top = values.max()
    study.figure(Figure(f'{name}_torques', f'{name}: |torque| about the moving COM, by source',
                        [Panel('|τ| (N·m)', series, yscale='log',
                               ylim=(max(values.min(), 1e-12 * top) / 3.0, 3.0 * top))]))


def _rates(arrays):
    a = find(arrays, 'refuel/angular_velocity')
    return a.t, a.fields['vector']


def _quaternions(arrays):
    a = find(arrays, 'refuel/attitude')
    return a.t, a.fields['quaternion']


def baseline_values(arrays):
    """The baseline's ω ratios and RMS torques (its log; the sweep's row is the transfer run's)."""
    t, w = _rates(arrays)
    out = {f'omega_ratio_{a}': w[-1, k] / w[0, k] if w[0, k] else math.nan
           for k, a in enumerate('xyz')}
    for topic, torque in arrays.items():
        if 'refuel/torque/' in topic:
            magnitude = np.linalg.norm(torque.fields['torque'], axis=1)
            out[f'torque_{topic.rsplit("/", 1)[-1]}_rms_nm'] = rms(torque.t, magnitude)
    return out


def results_table(study, row, free_row, baseline, start, end):
    study.add('| quantity | with transfer | baseline (no flow) | torque-free | I_ii(0)/I_ii(T) |',
              '|---|---|---|---|---|')
    for k, axis in enumerate('xyz'):
        key = f'omega_ratio_{axis}'
        study.add(f'| ω{axis}(T)/ω{axis}(0) | {_g(number(row, key))} | '
                  f'{_g(baseline[key])} | {_g(number(free_row, key))} | '
                  f'{start[k, k] / end[k, k]:.8g} |')
    for source in ('gravity_gradient', 'drag', 'srp', 'mass_flow'):
        key = f'torque_{source}_rms_nm'
        if key in row:
            study.add(f'| RMS {source} torque, N·m | {_g(number(row, key))} | '
                      f'{_g(baseline.get(key, math.nan))} | {_g(number(free_row, key))} | |')
    study.add(f'| largest attitude difference to the baseline | '
              f'{math.degrees(number(row, "attitude_dev_max_rad")):.4g}° | | '
              f'{math.degrees(number(free_row, "attitude_dev_max_rad")):.4g}° | |',
              f'| first 1° apart from the baseline | {_seconds(row)} | | '
              f'{_seconds(free_row)} | |', '')


def _seconds(row):
    t = number(row, 'attitude_dev_1deg_s')
    return 'never' if t != t else f'{t:g} s'


def _g(value, digits=8):
    return '—' if value != value else f'{value:.{digits}g}'


def findings(study, row, free_row, baseline, start, end, with_tr):
    mass = find(with_tr, 'refuel/mass_properties')
    iyy = mass.fields['inertia'][:, 1, 1]
    com = mass.fields['com'][:, 0]
    peak = int(np.argmax(iyy))
    if 0 < peak < len(iyy) - 1 and iyy[peak] > max(iyy[0], iyy[-1]) * (1 + 1e-9):
        shape = (f'I_yy rises from {iyy[0]:.6g} to a peak of {iyy[peak]:.6g} kg·m² at '
                 f't = {mass.t[peak]:.0f} s (İ_yy > 0: the transfer damps ω_y and ω_z), then '
                 f'falls to {iyy[-1]:.6g} (İ_yy < 0: it spins them up again)')
    elif iyy[-1] > iyy[0]:
        shape = (f'I_yy grows from {iyy[0]:.6g} to {iyy[-1]:.6g} kg·m² (İ_yy > 0 throughout: '
                 'the transfer damps ω_y and ω_z)')
    else:
        shape = (f'I_yy falls from {iyy[0]:.6g} to {iyy[-1]:.6g} kg·m² (İ_yy < 0: the '
                 'transfer spins ω_y and ω_z up)')
    free_ratio = number(free_row, 'omega_ratio_y')
    expected = start[1, 1] / end[1, 1]
    text = [f'**What the figures show.** {shape}. Torque-free, ω_y ends at '
            f'{free_ratio:.8g} of its start, against I_yy(0)/I_yy(T) = {expected:.8g} from '
            f'the mass properties (relative difference {abs(free_ratio / expected - 1):.1e}): '
            'I_yy ω_y is conserved about the principal axis, so the ratio depends on the fills '
            'only, not on the path.']
    env_ratio, alone = number(row, 'omega_ratio_y'), baseline['omega_ratio_y']
    text.append(f'In orbit ω_y ends at {env_ratio:.6g} of its start with the transfer and at '
                f'{alone:.6g} without it: the environment alone changes the rate by '
                f'{100 * (alone - 1):+.2f} %, the transfer {100 * (env_ratio / alone - 1):+.2f} '
                '% on top of it.')
    text.append(f'The COM moves {com[-1] - com[0]:+.4g} m along x (from {com[0]:.4g} m), '
                'which moves the lever arms of drag and solar pressure and, through I_C, '
                'changes the gravity-gradient torque:')
    for source in ('gravity_gradient', 'drag', 'srp'):
        key = f'torque_{source}_rms_nm'
        base = baseline.get(key)
        if key in row and base:
            change = 100 * (number(row, key) / base - 1)
            text.append(f'RMS {source.replace("_", " ")} {number(row, key):.4g} N·m with the '
                        f'transfer, {base:.4g} without ({change:+.1f} %).')
    study.add(' '.join(text), '')


def flow_rate_section(study):
    scenario = load_scenario(FLOW_CASE)
    rates = ','.join(f'{r:g}' for r in study.size.rates)
    rows, out = study.sweep('flow_rate', scenario, [f'transfer.rate={rates}'], baseline=True,
                            logs=True)
    free, _ = study.sweep('flow_rate_free', torque_free(scenario), [f'transfer.rate={rates}'])
    study.add('## Parametric flow rate', '',
              f'`refuel sweep {FLOW_CASE} --set transfer.rate={rates} --baseline --logs`, and '
              'the same torque-free (batched). The same 16.8 t moves at every rate; only the '
              'time it takes changes.', '',
              '| rate kg/s | duration s | ω_y(T)/ω_y(0) in orbit | torque-free | '
              'I_yy(0)/I_yy(T) | first 1° apart from the baseline | RMS gravity gradient N·m |',
              '|---|---|---|---|---|---|---|')
    for row, free_row in zip(rows, free):
        study.add(f'| {row["transfer.rate"]} | {number(row, "duration_s"):g} | '
                  f'{_g(number(row, "omega_ratio_y"), 6)} | '
                  f'{_g(number(free_row, "omega_ratio_y"), 10)} | '
                  f'{_g(number(free_row, "inertia_ratio_yy"), 10)} | '
                  f'{_seconds(row)} | '
                  f'{_g(number(row, "torque_gravity_gradient_rms_nm"), 4)} |')
    study.add('')
    series = []
    for k, row in enumerate(rows):
        arrays = load_log(out / 'logs' / f'run_{k:06d}')
        t, w = _rates(arrays)
        moved = find(arrays, 'refuel/transfer')
        x = np.interp(t, moved.t, moved.fields['data'][:, 1] - moved.fields['data'][0, 1])
        series.append(Series(f'{row["transfer.rate"]} kg/s', x, w[:, 1] / w[0, 1]))
    study.figure(Figure('flow_rate', f'{FLOW_CASE}: ω_y against the mass moved, per flow rate '
                        '(mission environment)', [Panel('ω_y(t)/ω_y(0)', series)],
                        xlabel='propellant moved (kg)'))
    spread = [number(r, 'omega_ratio_y') for r in free]
    moved = [number(r, 'transferred_kg') for r in free]
    if max(moved) - min(moved) > 1e-9 * max(moved):
        study.add(f'The runs were cut at {study.size.duration:g} s, so they moved different '
                  'amounts and end at different ratios (each its own I_yy(0)/I_yy(T)).', '')
    else:
        study.add(f'Torque-free, the end ratio is the same at every rate to '
                  f'{max(spread) - min(spread):.1e}: the rate sets only how long the transfer '
                  'takes.', '')
    apart = [f'{r["transfer.rate"]} kg/s: {_seconds(r)}' for r in rows]
    same = max(moved) - min(moved) <= 1e-9 * max(moved)
    study.add('In orbit the attitude is first 1° from the baseline\'s at ' + '; '.join(apart)
              + '.' + (' The end rates are those of the same mass moved; what the flow rate '
                       'changes is how long the environment acts on the changing stack, and '
                       'how long a difference in rate has to turn into a difference in '
                       'attitude.' if same else ''), '')


def monte_carlo_section(study):
    s = study.size
    scenario = load_scenario(MC_CASE)
    varies = [f'{k}={law}' for k, law, _ in MC_VARY]
    rows, _ = study.sweep('monte_carlo', scenario, varies=varies, samples=s.mc_samples,
                          baseline=True)
    free_varies = [v for v in varies if not v.startswith(('orbit', 'environment'))]
    free, _ = study.sweep('monte_carlo_free', torque_free(scenario), varies=free_varies,
                          samples=s.mc_free_samples)
    study.add('## Monte Carlo over the uncertain values', '',
              f'`{MC_CASE}`, every value its scenario file tags [U] or [P] drawn at once '
              '(numpy PCG64, seed 2026):', '', '| key | distribution | what |', '|---|---|---|')
    for key, law, what in MC_VARY:
        study.add(f'| `{key}` | {law} | {what} |')
    ok = [r for r in rows if r['status'] == 'ok']
    ok_free = [r for r in free if r['status'] == 'ok']
    study.add('', f'{len(ok)} of {len(rows)} runs in orbit with the environment (and their '
              f'baselines); {len(ok_free)} of {len(free)} torque-free (the orbit and drag keys '
              'left out), batched.', '',
              '| output | 5 % | median | 95 % |', '|---|---|---|---|')
    for label, values in (
            ('ω_y(T)/ω_y(0), in orbit', [number(r, 'omega_ratio_y') for r in ok]),
            ('ω_y(T)/ω_y(0), torque-free', [number(r, 'omega_ratio_y') for r in ok_free]),
            ('I_yy(0)/I_yy(T)', [number(r, 'inertia_ratio_yy') for r in ok_free]),
            ('attitude difference to baseline, deg',
             [math.degrees(number(r, 'attitude_dev_max_rad')) for r in ok]),
            ('RMS gravity-gradient torque, N·m',
             [number(r, 'torque_gravity_gradient_rms_nm') for r in ok])):
        p = np.percentile(values, [5, 50, 95])
        study.add(f'| {label} | {p[0]:.5g} | {p[1]:.5g} | {p[2]:.5g} |')
    gap = max(abs(number(r, 'omega_ratio_y') / number(r, 'inertia_ratio_yy') - 1)
              for r in ok_free)
    study.add('', f'Torque-free, every sample ends at its own I_yy(0)/I_yy(T) (largest '
              f'relative gap {gap:.1e}): the uncertainty in the damping is the uncertainty of '
              'the mass properties, whatever the rates or the flow rate.', '')
    orbit = np.sort([number(r, 'omega_ratio_y') for r in ok])
    alone = np.sort([number(r, 'omega_ratio_y') for r in ok_free])
    study.figure(Figure('monte_carlo', f'{MC_CASE}: distribution of ω_y(T)/ω_y(0)', [
        Panel('fraction of samples ≤', [
            Series(f'in orbit ({len(orbit)})', orbit, np.arange(1, len(orbit) + 1) / len(orbit)),
            Series(f'torque-free ({len(alone)})', alone,
                   np.arange(1, len(alone) + 1) / len(alone))])], xlabel='ω_y(T)/ω_y(0)'))


def effort_section(study):
    s = study.size
    loops = (('rate damping, torque-free (kp = 0)', True, 0.0),
             ('attitude hold in orbit (PD)', False, PD_DEFAULTS['kp']))
    study.add('## Control effort with and without transfer', '',
              'The example controller in the loop (`--controller pd`, ideal torque, true '
              'state, 10 Hz, RK4 at 0.1 s), each run against its baseline. Effort is ∫|τ_c| dt. '
              'The thesis cases flow heavy to light; *reversed* is the same stack after its '
              'transfer, the same amount flowing back.', '',
              '| case | flow | loop | effort with transfer N·m·s | without | change |',
              '|---|---|---|---|---|---|')
    changes = []
    for name in s.effort_cases:
        forward = load_scenario(name)
        for label, scenario in (('thesis', forward), ('reversed', reversed_flow(forward))):
            for loop_name, free, kp in loops:
                base = torque_free(scenario) if free else scenario
                loop = {'controller': 'pd', 'actuator': 'torque', 'feedback': 'truth',
                        'kp': kp, 'kd': PD_DEFAULTS['kd'], 'k_null': PD_DEFAULTS['k_null'],
                        'control_hz': 10.0, 'max_control_torque': 10.0}
                duration = s.effort_duration or default_duration(scenario)
                rows, _ = study.sweep(f'effort_{name}_{label}_{int(free)}', base, step=0.1,
                                      loop=loop, baseline=True, duration=duration)
                row = rows[0]
                a = number(row, 'effort_torque_integral_nms')
                b = number(row, 'baseline_effort_torque_integral_nms')
                changes.append((name, label, free, a / b - 1))
                study.add(f'| `{name}` | {label} | {loop_name} | {a:.6g} | {b:.6g} | '
                          f'{100 * (a / b - 1):+.2f} % |')
    study.add('', conclusion(changes), '')


def conclusion(changes):
    """The answer the effort table gives, written from it (a change within ±1 % counts as
    none)."""
    def group(direction, free):
        picked = [(n, c) for n, d, f, c in changes if d == direction and f == free]
        lower = [f'`{n}` {100 * c:+.1f} %' for n, c in picked if c < -0.01]
        higher = [f'`{n}` {100 * c:+.1f} %' for n, c in picked if c > 0.01]
        same = [f'`{n}`' for n, c in picked if abs(c) <= 0.01]
        parts = ([f'lower in {", ".join(lower)}'] if lower else []) + (
            [f'higher in {", ".join(higher)}'] if higher else []) + (
            [f'within ±1 % in {", ".join(same)}'] if same else [])
        return '; '.join(parts) or 'not run', bool(lower)
    text = ['**Does the data support the thesis?**']
    answers = []
    for free, what in ((True, 'rate damping of the free motion'),
                       (False, 'attitude hold in orbit')):
        forward, forward_lower = group('thesis', free)
        back, back_lower = group('reversed', free)
        text.append(f'{what[0].upper()}{what[1:]}: the effort is {forward} with the '
                    f'thesis\'s flow; {back} reversed.')
        where = [d for d, yes in (('the thesis\'s flow', forward_lower),
                                  ('the reversed flow', back_lower)) if yes]
        answers.append(f'for {what} with {" and ".join(where)}, in the cases named lower'
                       if where else f'not for {what}')
    text.append(f'The transfer lowers the effort {answers[0]}; {answers[1]}.')
    return ' '.join(text)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python -m refuel_ros.study.report',
                                     description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', default='docs', help='where study.md and study/ go')
    parser.add_argument('--quick', action='store_true', help='a reduced study (for tests)')
    parser.add_argument('--workers', type=int, default=None)
    parser.add_argument('--work', help='directory for the sweeps (default: a temporary one)')
    args = parser.parse_args(argv)
    size = QUICK if args.quick else Size()
    out = Path(args.out)
    shutil.rmtree(out / 'study', ignore_errors=True)
    with tempfile.TemporaryDirectory() as tmp:
        study = Study(out, args.work or tmp, size, args.workers)
        introduction(study)
        for name in size.cases:
            mission_section(study, name)
            print(f'study: {name} done', flush=True)
        flow_rate_section(study)
        print('study: flow rate done', flush=True)
        monte_carlo_section(study)
        print('study: Monte Carlo done', flush=True)
        effort_section(study)
    (out / 'study.md').write_text('\n'.join(study.lines).rstrip('\n') + '\n')
    print(f'study: {out / "study.md"} and {len(list((out / "study").glob("*.png")))} figures')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
