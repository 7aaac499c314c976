"""Scenario builders for tests: small stacks with known closed-form behaviour."""
from refuel_ros.scenario import scenario_from_dict


def two_tank(m_donor=800.0, m_receiver=200.0, separation=4.0, rate=1.0, amount=None,
             omega=(0.0, 0.01, 0.0), hub_inertia_box=None, min_rate=0.0, extra_bodies=(),
             capacity=None, euler_deg=(0.0, 0.0, 0.0)):
    # capacity: of the receiver (kg); the donor's is the total mass, so it never overflows.
    """A 1 kg hub at the origin and two point tanks on the x axis, `separation` m apart.

    hub_inertia_box: box edge (m) for the hub; the default 2.449 m cube gives the 1 kg hub
    J = 1 kg m^2 about every axis, as in the PHYSICS.md §6.1 two-tank case.
    """
    edge = hub_inertia_box or 6 ** 0.5
    total = m_donor + m_receiver
    transfer = {'from': 'donor', 'to': 'receiver', 'rate': rate,
                'max_rate': max(abs(rate), 1.0) * 10, 'min_rate': min_rate}
    if amount is not None:
        transfer['amount'] = amount
    return scenario_from_dict({
        'version': 1, 'name': 'two_tank_test',
        'bodies': [{'name': 'hub', 'mass': 1.0, 'shape': {'type': 'box', 'size': [edge] * 3},
                    'position': [0.0, 0.0, 0.0]}] + list(extra_bodies),
        'tanks': [
            {'name': 'donor', 'body': 'hub', 'position': [-separation / 2, 0.0, 0.0],
             'capacity': total, 'fuel': m_donor},
            {'name': 'receiver', 'body': 'hub', 'position': [separation / 2, 0.0, 0.0],
             'capacity': capacity or total, 'fuel': m_receiver},
        ],
        'transfer': transfer,
        'attitude': {'frame': 'eci', 'euler_321_deg': list(euler_deg),
                     'angular_velocity': list(omega)},
    }, source='<test two_tank>')


def mission(name, thrusters=None, **environment):
    """A built-in mission scenario with its environment replaced (default: all sources off)."""
    import yaml

    from refuel_ros.scenario import load_scenario, parse_scenario
    data = yaml.safe_load(open(load_scenario(name).source))
    data['environment'] = {'gravity_gradient': False, 'drag': False, 'srp': False,
                           'plume': False, **environment}
    if thrusters is not None:
        data['thrusters'] = thrusters
    return parse_scenario(yaml.safe_dump(data), source=f'<{name} test variant>')
