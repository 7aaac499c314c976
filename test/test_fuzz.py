"""Property-based fuzz (Hypothesis) of the two readers of untrusted files: the scenario loader
and the log reader (issue 22). Whatever the input, the answer is a value or one RefuelError
line, never another exception. The budget is fixed and the search derandomized, so CI runs
the same examples every time; nothing is written to a .hypothesis database."""
import contextlib
import copy
import io
import os
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from refuel_ros.cli import main
from refuel_ros.errors import RefuelError
from refuel_ros.log import BagReader
from refuel_ros.scenario import load_scenario, parse_scenario
from refuel_ros.scenario.loader import scenario_from_dict

BUDGET = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                  suppress_health_check=[HealthCheck.too_slow,
                                         HealthCheck.function_scoped_fixture])
MISSION = yaml.safe_load(open(load_scenario('oe_astro_nextsat_gnc').source))


def _leaves(data, path=()):
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _leaves(value, path + (i,))
    yield path


LEAVES = [p for p in _leaves(MISSION) if p]
HOSTILE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(),
    st.integers(min_value=2 ** 1000, max_value=2 ** 20000),  # past float, past str()'s cap
    st.text(max_size=40), st.none(), st.booleans(),
    st.lists(st.floats(allow_nan=True), max_size=5),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
    st.just('remove'))


def _one_line(exc):
    text = exc.one_line()
    assert '\n' not in text and len(text) < 2000, text
    return text


@BUDGET
@given(edits=st.lists(st.tuples(st.sampled_from(LEAVES), HOSTILE), min_size=1, max_size=4))
def test_any_edit_of_a_mission_file_is_a_scenario_or_one_line(edits):
    data = copy.deepcopy(MISSION)
    for path, value in edits:
        holder = data
        try:
            for key in path[:-1]:
                holder = holder[key]
            if value == 'remove':
                del holder[path[-1]]
            else:
                holder[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit took this path away
    try:
        scenario_from_dict(data, 'fuzz.yaml')
    except RefuelError as exc:
        assert _one_line(exc).startswith('fuzz.yaml')


@BUDGET
@given(text=st.one_of(st.text(max_size=400),
                      st.text(alphabet='{}[]:,-!&*|>\'"#%@`?\n 0123456789.xeabo', max_size=200)))
def test_any_text_is_a_scenario_or_one_line(text):
    try:
        parse_scenario(text, 'fuzz.yaml')
    except RefuelError as exc:
        assert _one_line(exc).startswith('fuzz.yaml')


@pytest.fixture(scope='module')
def small_log(tmp_path_factory):
    out = tmp_path_factory.mktemp('fuzzlog') / 'log'
    assert main(['simulate', 'centaur_10', '--duration', '3', '--out', str(out)]) == 0
    return next(out.glob('*.mcap')).read_bytes()


def _quiet(argv):
    with contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()) as err:
        status = main(argv)
    return status, err.getvalue()


@BUDGET
@given(data=st.data())
def test_any_damage_to_a_log_is_read_or_refused_in_one_line(small_log, data):
    """Truncated, overwritten or spliced bytes of a real log: BagReader reads it to the end or
    raises a RefuelError; `refuel info` and `refuel log repair` exit 0 or 2 with one line."""
    raw = bytearray(small_log)
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(raw)))
        how = data.draw(st.sampled_from(['cut', 'overwrite', 'insert']))
        junk = data.draw(st.binary(min_size=1, max_size=16))
        if how == 'cut':
            del raw[at:]
        elif how == 'overwrite':
            raw[at:at + len(junk)] = junk
        else:
            raw[at:at] = junk
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'fuzz_0.mcap'
        path.write_bytes(bytes(raw))
        try:
            reader = BagReader(path)
            for _ in reader.raw_messages(list(reader.topics)):
                pass
        except RefuelError as exc:
            _one_line(exc)
        for argv in (['info', str(path)], ['log', 'repair', tmp]):
            status, err = _quiet(argv)
            assert status in (0, 2) and 'Traceback' not in err, (argv, status, err)
            assert status == 0 or len(err.strip().splitlines()) == 1, (argv, err)
        assert os.listdir(tmp)  # a repair never leaves the directory empty
