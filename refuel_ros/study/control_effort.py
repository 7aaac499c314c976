"""The study's control-effort section: the example controller in the loop, each run against
its baseline, in the thesis's flow direction and reversed, and the answer the table gives."""
from ..control.gnc import PD_DEFAULTS
from ..runs import default_duration
from ..scenario import load_scenario
from .cases import torque_free, variant
from .document import number

LOOPS = (('rate damping, torque-free (kp = 0)', True, 0.0),
         ('attitude hold in orbit (PD)', False, PD_DEFAULTS['kp']))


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


def _jobs(size):
    """(tag, scenario, sweep settings, table cells) of every closed loop of the section."""
    jobs = []
    for name in size.effort_cases:
        forward = load_scenario(name)
        for label, scenario in (('thesis', forward), ('reversed', reversed_flow(forward))):
            for loop_name, free, kp in LOOPS:
                loop = {'controller': 'pd', 'actuator': 'torque', 'feedback': 'truth',
                        'kp': kp, 'kd': PD_DEFAULTS['kd'], 'k_null': PD_DEFAULTS['k_null'],
                        'control_hz': 10.0, 'max_control_torque': 10.0}
                duration = size.effort_duration or default_duration(scenario)
                jobs.append((f'effort_{name}_{label}_{int(free)}',
                             torque_free(scenario) if free else scenario,
                             {'step': 0.1, 'loop': loop, 'baseline': True,
                              'duration': duration}, (name, label, free, loop_name)))
    return jobs


def effort_section(study):
    study.add('## Control effort with and without transfer', '',
              'The example controller in the loop (`--controller pd`, ideal torque, true '
              'state, 10 Hz, RK4 at 0.1 s), each run against its baseline. Effort is ∫|τ_c| dt. '
              'The thesis cases flow heavy to light; *reversed* is the same stack after its '
              'transfer, the same amount flowing back.', '',
              '| case | flow | loop | effort with transfer N·m·s | without | change |',
              '|---|---|---|---|---|---|')
    jobs = _jobs(study.size)
    results = study.side_by_side([(tag, scenario, settings)
                                  for tag, scenario, settings, _ in jobs])
    changes = []
    for (_, _, _, (name, label, free, loop_name)), rows in zip(jobs, results):
        a = number(rows[0], 'effort_torque_integral_nms')
        b = number(rows[0], 'baseline_effort_torque_integral_nms')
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
