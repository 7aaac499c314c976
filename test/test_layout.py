"""The layout of docs/design.md, held: dynamics/ is the floor (numpy, scipy, the standard
library and itself), the packages import each other in one direction only, nothing imports
cli.py, and no file grows past what reads in one sitting."""
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / 'refuel_ros'
FLOOR_MAY_IMPORT = {'numpy', 'scipy'}


def _imports(path):
    """(absolute module names, refuel_ros subpackages) imported by one file."""
    package = path.relative_to(ROOT.parent).with_suffix('').parts[:-1]
    outside, inside = set(), set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                top = alias.name.split('.')[0]
                (inside if top == 'refuel_ros' else outside).add(
                    alias.name.split('.')[1] if top == 'refuel_ros' else top)
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = node.module.split('.')
                if parts[0] == 'refuel_ros':
                    inside.add(parts[1] if len(parts) > 1 else '')
                else:
                    outside.add(parts[0])
            else:
                base = list(package[:len(package) - node.level + 1])
                target = base + (node.module.split('.') if node.module else [])
                inside.add(target[1] if len(target) > 1 else '')
    return outside, inside


def _unit(path):
    """The package (or top-level module) a file belongs to."""
    parts = path.relative_to(ROOT).with_suffix('').parts
    return parts[0]


def test_dynamics_imports_only_numpy_scipy_and_itself():
    for path in (ROOT / 'dynamics').glob('*.py'):
        outside, inside = _imports(path)
        stdlib = set(sys.stdlib_module_names)
        assert outside <= FLOOR_MAY_IMPORT | stdlib, (path.name, outside - stdlib)
        assert inside <= {'dynamics'}, (path.name, inside)


def test_the_packages_import_each_other_in_one_direction():
    graph = {}
    for path in ROOT.rglob('*.py'):
        unit = _unit(path)
        graph.setdefault(unit, set()).update(u for u in _imports(path)[1] if u not in (unit, ''))
    done, path_stack = set(), []

    def visit(unit):
        if unit in path_stack:
            raise AssertionError('import cycle: ' + ' -> '.join(path_stack + [unit]))
        if unit in done:
            return
        path_stack.append(unit)
        for other in sorted(graph.get(unit, ())):
            visit(other)
        path_stack.pop()
        done.add(unit)
    for unit in sorted(graph):
        visit(unit)
    # the console script and python -m: __main__ -> startup -> cli
    assert [u for u, deps in graph.items() if 'cli' in deps] == ['startup']


def test_simulation_files_read_in_one_sitting():
    for path in (ROOT / 'simulation').glob('*.py'):
        assert len(path.read_text().splitlines()) <= 400, path.name


def test_the_integrators_and_the_sampler_name_no_part():
    """They ask the Coupling (dynamics/parts.py); only the composition (simulator.py) and a
    part's own glue (thrusting.py) name a part."""
    hub = ('rhs', 'fixed_step', 'adaptive', 'sampling', 'bounds', 'impulses', 'events',
           'state')
    for name in hub:
        tree = ast.parse((ROOT / 'simulation' / f'{name}.py').read_text())
        named = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                 and n.attr in ('line', 'slosh', 'wheels', 'rcs', 'thrusters')}
        assert not named, (name, named)
