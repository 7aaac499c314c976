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
