"""The scenario's JSON Schema (issue 19): written from the loader's own rules, published as
config/scenario.schema.json, met by every built-in file, and refusing what the loader refuses
on the hostile corpus the other tests hold, except the rules that join keys, which JSON
Schema cannot say (each named below with its reason)."""
import copy
import datetime
import json
import subprocess
import sys

import pytest
import yaml

from refuel_ros.errors import ScenarioError
from refuel_ros.scenario import builtin_names, load_scenario, scenario_data, scenario_from_dict
from refuel_ros.scenario.schema import schema_text

import test_hostile_files
import test_scenario

jsonschema = pytest.importorskip('jsonschema')
PUBLISHED = test_scenario.scenario_dir().parent / 'scenario.schema.json'
VALIDATOR = jsonschema.Draft202012Validator(json.loads(schema_text()))
# What the loader refuses and JSON Schema cannot: each is a rule between keys or values.
BEYOND_SCHEMA = {
    'fuel 50 kg exceeds': 'fuel <= capacity joins two keys',
    'no body named': 'a reference to a name defined elsewhere',
    'no tank named': 'a reference to a name defined elsewhere',
    'duplicate': 'names unique within a list',
    'transfer.rate: must be in': 'rate within [min_rate, max_rate] joins three keys',
    'cannot transfer to itself': 'from != to joins two keys',
    'must be finite': 'JSON has no NaN (an editor never sees one)',
    'perigee altitude': 'a (1 - e) above 100 km joins two keys',
    'ISO 8601': 'format: date-time is an annotation in draft 2020-12, not a check',
    'specular + diffuse': 'a sum of two keys',
    'firing windows with 0 <= start < end': 'start < end within each window',
}


def _json(value):
    """A YAML value as an editor's JSON sees it (an unquoted timestamp is a string)."""
    if isinstance(value, dict):
        return {k: _json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json(v) for v in value]
    if isinstance(value, (datetime.date, datetime.datetime)):
        return value.isoformat()
    return value


def _schema_refuses(data):
    return next(VALIDATOR.iter_errors(_json(data)), None) is not None


def _loader_error(data):
    try:
        scenario_from_dict(copy.deepcopy(data), 'bad.yaml')
    except ScenarioError as exc:
        return str(exc)
    return None


def test_the_published_schema_is_the_one_the_loader_writes():
    assert PUBLISHED.read_text() == schema_text(), \
        'run: python -m refuel_ros scenario schema > config/scenario.schema.json'
    jsonschema.Draft202012Validator.check_schema(json.loads(PUBLISHED.read_text()))


@pytest.mark.parametrize('name', builtin_names())
def test_every_built_in_scenario_meets_the_schema(name):
    data = scenario_data(open(load_scenario(name).source).read())
    errors = [e.message for e in VALIDATOR.iter_errors(_json(data))]
    assert not errors, errors[:3]


def _corpus():
    """(case, data) of every refused edit the scenario and hostile-file tests hold."""
    base = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    for i, (edit, _) in enumerate(test_scenario.BAD_EDITS + test_scenario.BAD_ORBIT_EDITS):
        data = copy.deepcopy(base)
        edit(data)
        yield f'scenario edit {i}', data
    for case, text in test_hostile_files.TEXT_CASES.items():
        try:
            data = scenario_data(text)
        except (yaml.YAMLError, RecursionError, ValueError, TypeError):
            continue  # refused before there is a document to check
        if isinstance(data, dict) and not _unprintable(data):
            yield case, data


def _unprintable(data):
    """An integer of over 4 300 digits somewhere: jsonschema's error message repr()s it and
    raises ValueError (the loader refuses it in one line: test_hostile_files)."""
    if isinstance(data, dict):
        return any(_unprintable(v) for v in data.values())
    if isinstance(data, list):
        return any(_unprintable(v) for v in data)
    return isinstance(data, int) and data.bit_length() > 14000


def test_the_schema_refuses_what_the_loader_refuses_on_the_hostile_corpus():
    checked = exempt = 0
    for case, data in _corpus():
        error = _loader_error(data)
        assert error, f'{case}: the loader accepts it'
        reason = next((why for key, why in BEYOND_SCHEMA.items() if key in error), None)
        if reason:
            exempt += 1
            continue
        assert _schema_refuses(data), f'{case}: the schema accepts what the loader refuses: ' \
            f'{error}'
        checked += 1
    assert checked >= 15 and exempt <= 12, (checked, exempt)


BAD_VALUES = (-1e308, 'text', None, {})  # beyond every range, each wrong kind


@pytest.mark.parametrize('name', ['oe_astro_nextsat_gnc', 'trmm_100_arrays'])
def test_schema_and_loader_agree_on_every_key_of_a_mission_file(name):
    """Each key of a mission file in turn set to a value of the wrong kind or out of every
    range, or removed: the loader and the schema both refuse, or both accept."""
    base = scenario_data(open(load_scenario(name).source).read())
    disagree = []
    for path in _leaves(base):
        for value in BAD_VALUES + ('remove',):
            data = copy.deepcopy(base)
            holder = data
            for key in path[:-1]:
                holder = holder[key]
            if value == 'remove':
                holder.pop(path[-1]) if isinstance(holder, dict) else None
            else:
                holder[path[-1]] = value
            error = _loader_error(data)
            if error and any(key in error for key in BEYOND_SCHEMA):
                continue
            if bool(error) != _schema_refuses(data):
                disagree.append((path, value, error))
    assert not disagree, disagree[:5]


def _leaves(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(node, list) and node and isinstance(node[0], (dict, list)):
        for i, value in enumerate(node):
            yield from _leaves(value, path + (i,))
    else:
        yield path


def _refuel(*args):
    return subprocess.run([sys.executable, '-m', 'refuel_ros', 'scenario', *args],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.process
def test_scenario_check_gives_the_loaders_message_and_schema_prints_it(tmp_path):
    ok = _refuel('check', 'trmm_100')
    assert ok.returncode == 0 and 'trmm_100.yaml: valid: trmm_100' in ok.stdout, ok
    data = yaml.safe_load(open(load_scenario('trmm_100').source))
    data['tanks'][1]['fuel'] = 1e9
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(data))
    refused = _refuel('check', str(bad))
    assert refused.returncode == 2 and refused.stdout == ''
    assert refused.stderr.strip() == f'refuel: error: {bad}: tanks[1].fuel: must be in ' \
        '[0, 1e+07] kg, got 1e+09'
    assert _refuel('schema').stdout == schema_text()
