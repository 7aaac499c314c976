"""Mass properties as engineers give them: measured inertia, turned shapes, panels (issue 10)."""
import math

import numpy as np
import pytest

from refuel_ros.simulation import Simulator
from refuel_ros.dynamics.stack import mass_model
from refuel_ros.environment.facets import body_facets
from refuel_ros.scenario import ScenarioError, load_scenario, scenario_from_dict


def _one_body(**body):
    base = {'name': 'sat', 'mass': 100.0, 'shape': {'type': 'box', 'size': [1.0, 2.0, 3.0]},
            'position': [0.0, 0.0, 0.0]}
    base.update(body)
    return scenario_from_dict({
        'version': 1, 'name': 'mass_inputs', 'bodies': [base],
        'tanks': [{'name': 'd', 'body': 'sat', 'position': [-0.1, 0, 0], 'capacity': 10.0,
                   'fuel': 5.0},
                  {'name': 'r', 'body': 'sat', 'position': [0.1, 0, 0], 'capacity': 10.0,
                   'fuel': 0.0}],
        'transfer': {'from': 'd', 'to': 'r', 'rate': 0.0, 'max_rate': 1.0},
        'attitude': {'frame': 'eci'}})


def _dry_inertia(scenario):
    return mass_model(scenario).dry_inertia[0]


def test_measured_inertia_replaces_the_shape_and_keeps_products():
    six = [12.0, 15.0, 20.0, -1.5, 0.7, 2.1]
    j = _dry_inertia(_one_body(inertia=six))
    assert np.array_equal(j, [[12.0, -1.5, 0.7], [-1.5, 15.0, 2.1], [0.7, 2.1, 20.0]])


@pytest.mark.parametrize('six, problem', [
    ([1.0, 1.0, 3.0, 0, 0, 0], 'triangle|rigid'), ([1.0, 1.0, -1.0, 0, 0, 0], 'positive|rigid'),
    ([1.0, 2.0, 3.0], r'\[ixx'), ([1.0, 2.0, 3.0, 0, 0, float('inf')], 'finite'),
    ([1.0, 1.0, 1.0, 5.0, 0, 0], 'rigid')])
def test_impossible_inertia_is_rejected(six, problem):
    with pytest.raises(ScenarioError, match=problem):
        _one_body(inertia=six)


def test_orientation_turns_the_shape_inertia_euler_and_quaternion_alike():
    """A 1 × 2 × 3 m box yawed 90°: its x and y moments swap (hand values m(b²+c²)/12)."""
    m = 100.0
    turned = _dry_inertia(_one_body(orientation={'euler_321_deg': [0.0, 0.0, 90.0]}))
    assert np.allclose(np.diag(turned), [m * (1 + 9) / 12, m * (4 + 9) / 12, m * (1 + 4) / 12],
                       atol=1e-12)
    s = math.sqrt(0.5)
    quat = _dry_inertia(_one_body(orientation={'quaternion_wxyz': [s, 0.0, 0.0, s]}))
    assert np.allclose(turned, quat, atol=1e-12)
    # an arbitrary turn keeps the principal moments
    odd = _dry_inertia(_one_body(orientation={'euler_321_deg': [10.0, 20.0, 30.0]}))
    assert np.allclose(np.linalg.eigvalsh(odd), sorted([m * 13 / 12, m * 10 / 12, m * 5 / 12]))
    assert abs(odd[0, 1]) > 1.0


def test_orientation_turns_the_faces():
    faces = body_facets(_one_body(orientation={'euler_321_deg': [0.0, 0.0, 90.0]}).bodies)
    by_normal = {tuple(np.round(f.normal, 12) + 0.0): f.area for f in faces}
    assert by_normal[(0.0, 1.0, 0.0)] == pytest.approx(2.0 * 3.0)  # the old +x face
    assert by_normal[(1.0, 0.0, 0.0)] == pytest.approx(1.0 * 3.0)


def test_panel_adds_plate_inertia_mass_and_two_faces():
    """A 2 × 4 m, 10 kg plate with normal z and its 2 m side along x: central moments
    m/12 (b², a², a² + b²) = (13.33, 3.33, 16.67) kg·m²; front and back plates of 8 m²."""
    panel = {'name': 'wing', 'size': [2.0, 4.0], 'axis': [1, 0, 0], 'normal': [0, 0, 1],
             'position': [0.0, 3.0, 0.0], 'mass': 10.0}
    scenario = _one_body(panels=[panel])
    model = mass_model(scenario)
    assert model.dry_mass.tolist() == [100.0, 10.0]
    assert np.allclose(model.dry_inertia[1], np.diag([10 * 16 / 12, 10 * 4 / 12, 10 * 20 / 12]))
    plates = [f for f in body_facets(scenario.bodies) if f.body == 'sat.wing']
    assert sorted(f.normal for f in plates) == [(0, 0, -1), (0, 0, 1)]
    assert all(f.area == 8.0 and f.centroid == (0.0, 3.0, 0.0) for f in plates)


@pytest.mark.parametrize('panel, problem', [
    ({'size': [2.0], 'normal': [0, 0, 1]}, 'size'),
    ({'size': [2.0, 4.0], 'normal': [0, 0, 0]}, 'zero'),
    ({'size': [2.0, 4.0], 'normal': [0, 0, 1], 'axis': [0, 0, 2]}, 'parallel'),
    ({'size': [2e3, 4.0], 'normal': [0, 0, 1]}, 'size'),
])
def test_bad_panels_are_rejected(panel, problem):
    full = {'name': 'p', 'position': [0, 1, 0], 'mass': 1.0, **panel}
    with pytest.raises(ScenarioError, match=problem):
        _one_body(panels=[full])


def test_trmm_with_arrays_keeps_the_mass_and_gains_inertia_and_plates():
    """trmm_100_arrays: same total mass as trmm_100 (the wings come out of TRMM's dry mass),
    more roll and yaw inertia, four more plates, and its thesis sibling unchanged."""
    plain, arrays = load_scenario('trmm_100'), load_scenario('trmm_100_arrays')
    a, b = Simulator(plain).sample(), Simulator(arrays).sample()
    assert a.mass == b.mass
    assert b.inertia[0][0] > a.inertia[0][0] + 500.0 and b.inertia[2][2] > a.inertia[2][2]
    assert len(body_facets(arrays.bodies)) == len(body_facets(plain.bodies)) + 4
    assert a.inertia[1][1] == pytest.approx(30455.0, rel=1e-4)  # PHYSICS.md §5.2 start
