"""Scenario loading and validation: every built-in loads; bad files fail with a clear key."""
import copy
import math

import pytest
import yaml

from refuel_ros.errors import ScenarioError
from refuel_ros.scenario import (
    DEFAULT_SCENARIO, builtin_names, load_scenario, parse_scenario, scenario_dir)

MISSION_CASES = ['oe_astro_nextsat', 'trmm_100', 'trmm_85', 'trmm_70', 'trmm_55',
                 'centaur_0p5', 'centaur_1', 'centaur_2p5', 'centaur_10']


def _base():
    return yaml.safe_load((scenario_dir() / 'oe_astro_nextsat.yaml').read_text())


def _error(data):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(yaml.safe_dump(data), source='bad.yaml')
    return str(info.value)


def test_every_mission_case_is_built_in_and_loads():
    assert set(MISSION_CASES) <= set(builtin_names())
    assert DEFAULT_SCENARIO in builtin_names()
    for name in MISSION_CASES:
        sc = load_scenario(name)
        assert sc.name == name and sc.description
        assert sc.text.startswith('#')  # the file itself, comments included, for logs


def test_trmm_amounts_are_the_thesis_percentages():
    for pct in (100, 85, 70, 55):
        assert load_scenario(f'trmm_{pct}').transfer.amount == pytest.approx(890 * pct / 100)


def test_centaur_rates_are_the_thesis_cases():
    rates = {n: load_scenario(n).transfer.rate for n in MISSION_CASES if 'centaur' in n}
    assert sorted(rates.values()) == [0.5, 1.0, 2.5, 10.0]


def test_unknown_scenario_name_lists_the_choices():
    with pytest.raises(ScenarioError, match='choose one of .*trmm_100'):
        load_scenario('trmm_101')


BAD_EDITS = [
    (lambda d: d['bodies'][1].update(mass=-3.0),
     r'bad.yaml: bodies\[1\].mass: must be in \[0.001, 1e\+07\] kg'),
    (lambda d: d['bodies'][0].update(colour='red'), r'bodies\[0\].colour: unknown key'),
    (lambda d: d['orbit'].update(inclination=46.0), r'orbit.inclination: .*use inclination_deg'),
    (lambda d: d['tanks'][1].update(fuel=50.0), r'tanks\[1\].fuel: fuel 50 kg exceeds'),
    (lambda d: d['tanks'][0].update(body='nowhere'), r"tanks\[0\].body: no body named 'nowhere'"),
    (lambda d: d['transfer'].update(rate=0.5), r'transfer.rate: must be in \[0, 0.05\]'),
    (lambda d: d['transfer'].update({'to': 'donor'}), r'transfer.to: a tank cannot transfer'),
    (lambda d: d['bodies'][0].update(position=[0.0, 1.0]), r'bodies\[0\].position: .*3 numbers'),
    (lambda d: d['bodies'][0].update(mass='heavy'), r'bodies\[0\].mass: must be a number'),
    (lambda d: d['bodies'][0].update(mass=float('nan')), r'bodies\[0\].mass: must be finite'),
    (lambda d: d.update(version=2), r'version: unsupported version 2'),
    (lambda d: d.pop('transfer'), r'transfer: missing required key'),
    (lambda d: d.pop('orbit'), r'attitude.frame: frame lvlh needs an orbit'),
    (lambda d: d['attitude'].update(euler_321_deg=[0, 90, 0]), r'pitch must be within'),
    (lambda d: d['bodies'][0]['shape'].update(type='sphere'), r'shape.type: must be one of'),
]


@pytest.mark.parametrize('edit, expected', BAD_EDITS)
def test_bad_scenarios_name_file_key_and_problem(edit, expected):
    data = copy.deepcopy(_base())
    edit(data)
    assert __import__('re').search(expected, _error(data)), _error(data)


BAD_ORBIT_EDITS = [
    (lambda d: d['orbit'].update(semi_major_axis=7e6), r'orbit: give exactly one of altitude'),
    (lambda d: d['orbit'].update(eccentricity=0.5), r'orbit.eccentricity: perigee altitude'),
    (lambda d: d['orbit'].update(epoch='yesterday'), r'orbit.epoch: must be an ISO 8601'),
    (lambda d: d['bodies'][0].update(optical={'specular': 0.7, 'diffuse': 0.6}),
     r'bodies\[0\].optical: specular \+ diffuse must be <= 1'),
    (lambda d: d['environment'].update(plume=True), r'environment: plume: true needs a thrusters'),
    (lambda d: d.update(thrusters=[{'name': 't', 'body': 'astro', 'position': [0, 0, 0],
                                    'direction': [0, 0, 0], 'thrust': 1.0,
                                    'schedule': [[0, 1]]}]), r'thrusters\[0\].direction'),
    (lambda d: d.update(thrusters=[{'name': 't', 'body': 'astro', 'position': [0, 0, 0],
                                    'direction': [1, 0, 0], 'thrust': 1.0,
                                    'schedule': [[5, 1]]}]), r'thrusters\[0\].schedule'),
    (lambda d: d['environment'].update(drag={'cd': 2.2, 'cd_model': 'fancy'}),
     r'environment.drag.cd_model: must be one of constant, altitude'),
]


@pytest.mark.parametrize('edit, expected', BAD_ORBIT_EDITS)
def test_bad_orbit_environment_and_thruster_keys(edit, expected):
    data = copy.deepcopy(_base())
    edit(data)
    assert __import__('re').search(expected, _error(data)), _error(data)


def test_orbit_epoch_elements_and_thrusters_are_read():
    data = _base()
    data['orbit'] = {'semi_major_axis': 7.0e6, 'eccentricity': 0.01, 'inclination_deg': 51.6,
                     'raan_deg': 10.0, 'arg_perigee_deg': 30.0, 'arg_latitude_deg': 45.0,
                     'epoch': '2007-04-01T06:30:00Z', 'j2': True}
    data['thrusters'] = [{'name': 'rcs', 'body': 'nextsat', 'position': [1.0, 0.0, 0.0],
                          'direction': [0.0, 2.0, 0.0], 'thrust': 4.0,
                          'schedule': [[10, 20], [30, 31.5]]}]
    sc = parse_scenario(yaml.safe_dump(data), 'ok.yaml')
    assert sc.orbit.true_anomaly == pytest.approx(math.radians(15.0))
    assert sc.orbit.epoch.hour == 6 and sc.orbit.epoch.tzinfo is not None and sc.orbit.j2
    assert sc.thrusters[0].direction == (0.0, 1.0, 0.0)
    assert sc.thrusters[0].schedule == ((10.0, 20.0), (30.0, 31.5))


def test_environment_without_orbit_is_refused():
    data = _base()
    data.pop('orbit')
    data['attitude']['frame'] = 'eci'
    assert 'environment: environment torques (gravity_gradient, drag, srp) need an orbit' \
        in _error(data)


def test_singular_inertia_is_refused_with_a_fix():
    data = _base()
    for body in data['bodies']:
        body['shape'] = {'type': 'point'}
    for tank in data['tanks']:
        tank.update(model='point', position=[-0.9 if tank['name'] == 'donor' else 0.5, 0, 0])
    assert 'inertia about the centre of mass is singular' in _error(data)
    assert 'give the bodies a box or cylinder shape' in _error(data)


def test_yaml_syntax_and_duplicate_keys_are_reported():
    with pytest.raises(ScenarioError, match=r'bad.yaml:2:\d+: not valid YAML'):
        parse_scenario('version: 1\nname: [unclosed', source='bad.yaml')
    with pytest.raises(ScenarioError, match="duplicate key 'name'"):
        parse_scenario('version: 1\nname: a\nname: b\n', source='bad.yaml')


def test_scientific_notation_without_sign_is_a_number():
    text = (scenario_dir() / 'oe_astro_nextsat.yaml').read_text()
    assert 'altitude: 490.0e3' in text
    assert load_scenario('oe_astro_nextsat').orbit.semi_major_axis == 6378.137e3 + 490e3


def test_scenario_file_by_path(tmp_path):
    path = tmp_path / 'mine.yaml'
    data = _base()
    data['name'] = 'mine'
    path.write_text(yaml.safe_dump(data))
    assert load_scenario(str(path)).name == 'mine'
    with pytest.raises(ScenarioError, match='cannot read'):
        load_scenario(str(tmp_path / 'missing.yaml'))
