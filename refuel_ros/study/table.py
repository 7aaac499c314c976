"""summary.csv and summary.md of a sweep: one row per finished run, in run order.

Numbers are written as Python's shortest round-trip repr, so that two sweeps that computed
the same bits write the same bytes (a local and a Dask run are compared byte for byte); an
empty CSV cell is a ratio with no meaning (ω_i(0) = 0) or a run without that column. Both
files are replaced atomically (written beside, then renamed): a Ctrl-C or a kill while
writing leaves the previous complete table.
"""
import csv
import io
import math
import os
from pathlib import Path

import yaml


def columns(keys, rows):
    """The header: run, the varied keys, every metric in first-seen order, status."""
    seen = {}
    for row in rows:
        for name in row:
            seen.setdefault(name, None)
    return ['run', *keys, *seen, 'status']


def write(out, keys, results, values, header_lines):
    """Write out/summary.csv and out/summary.md for results ([execute.Result], any order);
    values[i]: the varied values of run i. Returns the two paths."""
    results = sorted(results, key=lambda r: r.index)
    names = columns(keys, [r.row for r in results])
    table = [[str(r.index), *(cell(v) for _, v in values[r.index]),
              *(cell(r.row.get(n, math.nan)) for n in names[1 + len(keys):-1]), r.status]
             for r in results]
    text = io.StringIO()
    writer = csv.writer(text, lineterminator='\n')
    writer.writerow(names)
    writer.writerows(table)
    out = Path(out)
    csv_path, md_path = out / 'summary.csv', out / 'summary.md'
    _replace(csv_path, text.getvalue())
    _replace(md_path, _markdown(names, table, header_lines))
    return csv_path, md_path


def cell(value):
    """A number in full; a --set value as YAML reads it back (null, true, [1, 2])."""
    if isinstance(value, float):
        return '' if math.isnan(value) else repr(value)
    if isinstance(value, (int, str)) and not isinstance(value, bool):
        return str(value)
    return yaml.safe_dump(value, default_flow_style=True, width=10 ** 6).strip() \
        .removesuffix('...').strip()


def _markdown(names, table, header_lines):
    lines = [*header_lines, '']
    lines.append('| ' + ' | '.join(names) + ' |')
    lines.append('|' + '|'.join('---' for _ in names) + '|')
    for cells in table:
        lines.append('| ' + ' | '.join(_md(_short(c)) for c in cells) + ' |')
    return '\n'.join(lines) + '\n'


def _md(cell):
    """A cell on one line of a Markdown table."""
    return ' '.join(cell.split()).replace('|', '\\|')


def _short(cell):
    """A CSV cell with 6 significant digits (the CSV keeps them all)."""
    try:
        return f'{float(cell):.6g}' if cell not in ('', 'ok') else (cell or '—')
    except ValueError:
        return cell


def _replace(path, text):
    tmp = path.with_name(f'.{path.name}.tmp')
    with open(tmp, 'w', encoding='utf-8') as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
