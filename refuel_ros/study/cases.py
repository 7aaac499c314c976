"""The seed study's nine mission cases, and the variants the study compares them with."""
import copy

import yaml

from ..scenario import scenario_data, scenario_from_dict

MISSION_CASES = ('oe_astro_nextsat', 'trmm_100', 'trmm_85', 'trmm_70', 'trmm_55',
                 'centaur_0p5', 'centaur_1', 'centaur_2p5', 'centaur_10')


def variant(scenario, label, edit):
    """Scenario with edit(data) applied to a copy of its dictionary."""
    data = copy.deepcopy(scenario_data(scenario.text))
    edit(data)
    data['name'] = f'{scenario.name}_{label}'
    return scenario_from_dict(data, f'{scenario.name} ({label})',
                              yaml.safe_dump(data, sort_keys=False))


def torque_free(scenario):
    """The thesis's torque-free case: no orbit, no environment, the same initial attitude and
    rates read in eci (the stack's own axes are unchanged)."""
    def edit(data):
        data.pop('orbit', None)
        data.pop('environment', None)
        data['attitude']['frame'] = 'eci'
        data['attitude'].pop('rate_frame', None)
    return variant(scenario, 'torque_free', edit)
