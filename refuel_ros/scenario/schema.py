"""The JSON Schema of the scenario format, written from the rules the loader reads with
(scenario/spec.py tables in each section module): editors complete and check a file with it;
``refuel scenario check`` gives the loader's own messages, which also cover the rules that
join keys (docs/scenarios.md)."""
import json

from .loader import SCENARIO
from .model import VERSION


def scenario_schema():
    """The JSON Schema (draft 2020-12) of a scenario file, as a dict."""
    out = {'$schema': 'https://json-schema.org/draft/2020-12/schema',
           'title': f'refuel_ros scenario, version {VERSION}',
           'description': 'A docked stack and a propellant transfer between two of its '
                          'tanks. Units SI; angles in degrees only in keys ending in _deg.'}
    out.update(SCENARIO.json())
    out['allOf'] = out.get('allOf', []) + list(JOINED)
    return out


def schema_text():
    return json.dumps(scenario_schema(), indent=2, ensure_ascii=False) + '\n'


def _needs_orbit(condition):
    return {'if': condition, 'then': {'required': ['orbit']}}


_ON = {'anyOf': [{'const': True}, {'type': 'object'}]}
# Rules across sections that JSON Schema can say (the loader says the same in its words).
JOINED = (
    _needs_orbit({'required': ['attitude'], 'properties': {
        'attitude': {'anyOf': [{'required': ['frame'], 'properties': {'frame': {
            'const': 'lvlh'}}}, {'required': ['rate_frame'], 'properties': {'rate_frame': {
                'const': 'lvlh'}}}]}}}),
    _needs_orbit({'required': ['environment'], 'properties': {'environment': {'anyOf': [
        {'required': [key], 'properties': {key: _ON}}
        for key in ('gravity_gradient', 'drag', 'srp', 'plume')] + [
        {'required': ['magnetic'], 'properties': {'magnetic': {'type': 'object'}}}]}}}),
    {'if': {'required': ['environment'], 'properties': {'environment': {
        'required': ['plume'], 'properties': {'plume': {'const': True}}}}},
     'then': {'anyOf': [{'required': ['thrusters']}, {
         'required': ['actuators'], 'properties': {'actuators': {
             'required': ['thrusters']}}}]}},
)
