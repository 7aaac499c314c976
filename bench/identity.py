"""Logs that must not change when the code is rearranged (the architecture issue).

Runs `refuel simulate --out` for every built-in scenario (the adaptive integrator), a fixed
step (sim_node's RK4) for each, and the closed loop with the example controller, and prints
one sha256 of the .mcap per case. With --check FILE it compares against a list written
before: a redesign that keeps behaviour leaves every line equal. When behaviour is meant to
change, the list is written again in the commit that changes it, which says why.

    python bench/identity.py > bench/identity.sha256
    python bench/identity.py --check bench/identity.sha256
"""
import argparse
import hashlib
import subprocess
import sys
import tempfile
from pathlib import Path

from refuel_ros.scenario import builtin_names

FIXED = ['--step', '0.05', '--rate', '1', '--duration', '120']
LOOP = ['--controller', 'pd', '--duration', '300']


def cases():
    for name in builtin_names():
        yield f'{name} adaptive', [name]
        yield f'{name} fixed', [name, *FIXED]
    yield 'oe_astro_nextsat_gnc pd wheels sensors', [
        'oe_astro_nextsat_gnc', *LOOP, '--actuator', 'wheels', '--feedback', 'sensors']
    yield 'trmm_100 pd torque', ['trmm_100', *LOOP]


def digest(args, out):
    subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', *args, '--out', str(out)],
                   check=True, capture_output=True)
    return hashlib.sha256(next(out.glob('*.mcap')).read_bytes()).hexdigest()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--check', help='a list written by this script to compare with')
    args = parser.parse_args()
    expected = {}
    if args.check:
        for line in Path(args.check).read_text().splitlines():
            sha, _, case = line.partition('  ')
            expected[case] = sha
    differ = 0
    with tempfile.TemporaryDirectory() as tmp:
        for i, (case, argv) in enumerate(cases()):
            # named by the case: the directory's name is in the log, so a run numbered in
            # order would change when a scenario is added before it
            sha = digest(argv, Path(tmp) / case.replace(' ', '_'))
            mark = '' if not expected or expected.get(case) == sha else '  DIFFERS'
            differ += bool(mark)
            print(f'{sha}  {case}{mark}', flush=True)
    if expected:
        print(f'{differ} of {i + 1} differ', file=sys.stderr)
    return 1 if differ else 0


if __name__ == '__main__':
    sys.exit(main())
