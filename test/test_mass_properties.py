"""Mass properties: shapes, COM, parallel axis, and the exact inertia-rate identity."""
import numpy as np
import pytest

from refuel_ros.dynamics.mass import (
    TransferInertia, box_inertia, combine, cylinder_inertia, parallel_axis)
from refuel_ros.dynamics.stack import mass_model
from refuel_ros.scenario import load_scenario
from refuel_ros.scenario import scenario_from_dict


def _model_with_products():
    """Three dry parts off the docking axis and three tanks (point, sphere, uniform)."""
    return scenario_from_dict({
        'version': 1, 'name': 'products',
        'bodies': [
            {'name': 'a', 'mass': 500.0, 'shape': {'type': 'box', 'size': [2.0, 1.5, 1.0]},
             'position': [-1.0, 0.1, 0.0]},
            {'name': 'b', 'mass': 120.0, 'shape': {'type': 'cylinder', 'radius': 0.4,
                                                   'length': 2.0, 'axis': 'y'},
             'position': [1.2, -0.3, 0.4]},
            {'name': 'arm', 'mass': 40.0, 'shape': {'type': 'point'},
             'position': [0.2, 1.5, -0.7]},
        ],
        'tanks': [
            {'name': 'd', 'body': 'a', 'model': 'sphere', 'radius': 0.5,
             'position': [-1.3, 0.2, 0.1], 'capacity': 300.0, 'fuel': 250.0},
            {'name': 'r', 'body': 'b', 'model': 'point', 'position': [1.1, -0.2, 0.5],
             'capacity': 100.0, 'fuel': 10.0},
            {'name': 'u', 'body': 'a', 'model': 'uniform', 'capacity': 50.0, 'fuel': 20.0},
        ],
        'transfer': {'from': 'd', 'to': 'r', 'rate': 0.5, 'max_rate': 1.0},
        'attitude': {'frame': 'eci'},
    })


def test_box_and_cylinder_inertia_match_hand_values():
    np.testing.assert_allclose(np.diag(box_inertia(12.0, (1.0, 2.0, 3.0))), [13.0, 10.0, 5.0])
    j = cylinder_inertia(6.0, 1.0, 2.0, axis=0)
    np.testing.assert_allclose(np.diag(j), [3.0, 6.0 * (3 + 4) / 12, 6.0 * (3 + 4) / 12])


def test_parallel_axis_operator_matches_definition():
    q = np.array([1.0, -2.0, 0.5])
    s = parallel_axis(q)
    for u in np.eye(3):  # uᵀ S u = |q × u|² (squared distance of q from the axis u)
        assert u @ s @ u == pytest.approx(np.linalg.norm(np.cross(q, u)) ** 2, rel=1e-15)


def test_com_definition_first_moment_vanishes_about_com():
    """PHYSICS.md §2 check 2: Σ m_k q_k = 0 about the computed C, to 1e-12·M·D."""
    sc = _model_with_products()
    model = mass_model(sc)
    fuel = np.array([t.fuel for t in sc.tanks])
    props = model.properties(fuel)
    masses = np.concatenate([model.dry_mass, fuel])
    positions = np.concatenate([model.dry_position, model.tank_position])
    first_moment = masses @ (positions - props.com)
    span = np.ptp(positions, axis=0).max()
    assert np.abs(first_moment).max() <= 1e-12 * props.mass * span


def test_inertia_rate_identity_matches_central_difference():
    """PHYSICS.md §2 check 3: Eq. (1) against a central difference of I_C(t), 1e-7 relative."""
    sc = _model_with_products()
    model = mass_model(sc)
    fuel = np.array([t.fuel for t in sc.tanks])
    fuel_rate = np.array([-0.7, 0.5, 0.2])  # any closed redistribution: Σ ṁ = 0
    h = 1e-3
    numeric = (model.properties(fuel + h * fuel_rate).inertia
               - model.properties(fuel - h * fuel_rate).inertia) / (2 * h)
    exact = model.inertia_rate(fuel, fuel_rate)
    assert np.abs(exact - numeric).max() <= 1e-7 * np.abs(exact).max()
    assert np.abs(exact[0, 1]) > 0.0  # products of inertia are exercised


def test_transfer_polynomial_is_exact_for_every_fill():
    """I_C(x) = c0 + x c1 + x² c2 and İ = ẋ(c1 + 2x c2) equal the general part sums."""
    sc = _model_with_products()
    model = mass_model(sc)
    fuel0 = np.array([t.fuel for t in sc.tanks])
    poly = TransferInertia.from_model(model, fuel0, 0, 1)
    for x in (-10.0, 0.0, 37.5, 90.0):
        fuel = fuel0 + x * np.array([-1.0, 1.0, 0.0])
        props = model.properties(fuel)
        np.testing.assert_allclose(poly.inertia(x), props.inertia, rtol=0, atol=1e-11 * 1e3)
        np.testing.assert_allclose(poly.rate(x, 0.5), model.inertia_rate(fuel, [-0.5, 0.5, 0.0]),
                                   rtol=0, atol=1e-12 * 1e3)


def test_point_mass_transverse_inertia_closed_form():
    """I_t = m1 m2 D² / M for two point masses (PHYSICS.md §1.3)."""
    props = combine([800.0, 200.0], [[-2.0, 0, 0], [2.0, 0, 0]], np.zeros((2, 3, 3)))
    assert props.inertia[1, 1] == pytest.approx(800 * 200 * 16 / 1000, rel=1e-14)
    assert props.inertia[0, 0] == 0.0
    assert props.com[0] == pytest.approx(-1.2, rel=1e-15)


@pytest.mark.parametrize('name, start, end', [
    ('oe_astro_nextsat', 909.7, 921.5),       # PHYSICS.md §5.1
    ('trmm_100', 3.045e4, 3.372e4),          # §5.2
    ('centaur_1', 5.89e5, 8.62e5),           # §5.3
])
def test_mission_inertia_matches_physics_reference(name, start, end):
    sc = load_scenario(name)
    model = mass_model(sc)
    fuel = np.array([t.fuel for t in sc.tanks])
    poly = TransferInertia.from_model(model, fuel, 0, 1)
    assert poly.inertia(0.0)[1, 1] == pytest.approx(start, rel=2e-3)
    assert poly.inertia(sc.transfer.amount)[1, 1] == pytest.approx(end, rel=2e-3)
