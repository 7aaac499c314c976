"""Layout files: the one `refuel simulate --out` writes beside its log, and `refuel layout
SCENARIO_OR_LOG` (the layouts themselves: layout.py)."""
import os
import sys
from pathlib import Path

from . import layout
from .errors import LogWriteError, RefuelError

LAYOUT_FILE = 'foxglove_layout.json'  # beside a log: import it in Foxglove or Lichtblick


def beside_log(directory, scenario, torque_sources):
    """Write the run's layout into its log directory; returns the file's path."""
    path = Path(directory) / LAYOUT_FILE
    try:
        path.write_text(layout.text(scenario, torque_sources), encoding='utf-8')
    except OSError as exc:
        raise LogWriteError(f'{path}: {exc.strerror or exc}; the log itself is complete') \
            from None
    return path


def write_layout(source, out=None):
    """The layout of a scenario (by name or file) or of a log's scenario record, to the new
    file out, or to standard output."""
    scenario, sources, status = _source(source)
    text = layout.text(scenario, sources, status)
    if out is None:
        sys.stdout.write(text)
        return
    if os.path.lexists(out):
        raise RefuelError(f'{out}: already exists; choose a new file')
    try:
        Path(out).write_text(text, encoding='utf-8')
    except OSError as exc:
        raise RefuelError(f'{out}: {exc.strerror or exc}') from None
    print(f'layout        {out}')


def _source(source):
    """(scenario, torque sources, /diagnostics status name) of a log with a scenario
    record (the status its run reported), or of a scenario (a live sim_node's)."""
    from .messages import DIAGNOSTICS, TORQUE_PREFIX
    from .scenario import load_scenario, parse_scenario
    path = Path(source)
    if path.is_dir() or path.suffix == '.mcap':
        from .log import BagReader
        bag = BagReader(path)
        text = bag.metadata.get('refuel_ros', {}).get('scenario')
        if text is None:
            raise RefuelError(f'{source}: no refuel_ros scenario record in this log; give '
                              'the scenario instead (refuel layout SCENARIO)')
        prefix = '/' + TORQUE_PREFIX
        sources = [t[len(prefix):] for t in bag.topics if t.startswith(prefix)]
        status = layout.OFFLINE_STATUS
        if DIAGNOSTICS in bag.topics:
            status = next((m.status[0].name for _, _, m in bag.messages([DIAGNOSTICS])
                           if m.status), status)
        return parse_scenario(text, f'{source} (stored scenario)'), sources, status
    from .simulation import Simulator
    scenario = load_scenario(source)
    return scenario, list(Simulator(scenario).sample().torques), layout.LIVE_STATUS
