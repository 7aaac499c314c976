"""`make study` in its reduced form: docs/study.md and every figure it links, from scratch."""
import re

import pytest

from refuel_ros.study import report


@pytest.mark.process
def test_the_reduced_study_writes_every_section_figure_and_number(tmp_path):
    assert report.main(['--quick', '--out', str(tmp_path), '--workers', '2']) == 0
    text = (tmp_path / 'study.md').read_text()
    for heading in ('## Orbital Express', '## Centaur at 10 kg/s', '## Parametric flow rate',
                    '## Monte Carlo over the uncertain values',
                    '## Control effort with and without transfer'):
        assert heading in text
    links = re.findall(r'!\[[^\]]*\]\((study/[^)]+\.png)\)', text)
    assert len(links) == 3 * 2 + 2 and len(set(links)) == len(links)
    for link in links:
        assert (tmp_path / link).stat().st_size > 10_000
    assert sorted(p.name for p in (tmp_path / 'study').iterdir()) == sorted(
        link.split('/')[1] for link in links)
    # the torque-free ratio against I(0)/I(T), written from the runs: equal to round-off
    gaps = [float(g) for g in re.findall(r'\(relative difference ([0-9.e+-]+)\)', text)]
    assert len(gaps) == 2 and max(gaps) < 1e-12
    assert 'nan' not in text.lower() and 'Reduced run' in text
    assert text.count('\n| `oe_astro_nextsat` |') == 4  # effort: 2 directions x 2 loops


@pytest.mark.process
@pytest.mark.parametrize('after', ['oe_astro_nextsat done', 'Monte Carlo done'])
def test_ctrl_c_ends_the_study_in_one_line_and_leaves_the_docs_as_they_were(tmp_path, after):
    """Issue 25: Ctrl-C ended `make study` in a traceback (RuntimeError: the sweep ... ended
    with status 130), after it had already removed docs/study/. Now: status 130, one line,
    and study.md and study/ untouched (the figures go to a staging directory first). Once in
the sweeps of one case, once in the control-effort sweeps, which run side by side."""
    import os
    import signal
    import subprocess
    import sys
    from processes import LineReader
    (tmp_path / 'study').mkdir()
    (tmp_path / 'study' / 'old.png').write_bytes(b'old figure')
    (tmp_path / 'study.md').write_text('old study\n')
    proc = subprocess.Popen([sys.executable, '-m', 'refuel_ros.study.report', '--quick',
                             '--out', str(tmp_path), '--workers', '2'],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, stdin=subprocess.DEVNULL)
    reader = LineReader(proc)
    try:
        reader.wait_for(f'study: {after}', timeout=300)
    finally:
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
    proc.wait(timeout=120)
    out = ''.join(reader.lines) + reader.rest()
    assert proc.returncode == 130, out
    assert 'Traceback' not in out
    assert out.strip().splitlines()[-1].startswith('study: interrupted;')
    assert (tmp_path / 'study.md').read_text() == 'old study\n'
    assert [p.name for p in (tmp_path / 'study').iterdir()] == ['old.png']
    assert not (tmp_path / '.study.partial').exists()
