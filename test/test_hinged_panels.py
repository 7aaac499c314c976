"""Hinged panels (issue 23, docs/physics.md, hinged panels).

Oracles, none of them the code's formula restated:
- the hub and each panel as separate rigid bodies, their Newton–Euler equations with the
  hinge's constraint force and moment as unknowns, solved here with numpy and integrated with
  scipy (the part instead eliminates the constraints and works about the system COM);
- the whole system's angular momentum, constant in a torque-free run with the panels moving
  and propellant flowing; the energy identity dE/dt = ω·τ − Σ c θ̇² at ṁ = 0;
- the held-base frequency √(k / (m b²/3)) / 2π of a plate on its root edge;
- the plates' geometry turned by scipy's Rotation, for drag and SRP and the markers.
"""
import math

import numpy as np
import pytest
import yaml
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from refuel_ros.errors import SimulationError
from refuel_ros.log import BagReader, types, write_trajectory
from refuel_ros.markers import MarkerBuilder
from refuel_ros.messages import PANELS
from refuel_ros.scenario import ScenarioError, load_scenario, scenario_from_dict
from refuel_ros.simulation import Simulator

BODIES = [('a', 300.0, (2.0, 2.0, 2.0), (-1.0, 0.0, 0.0)),
          ('b', 200.0, (1.5, 1.0, 2.0), (2.0, 0.0, 0.0))]
TANKS = [('donor', 'a', (-1.2, 0.1, 0.0), 400.0), ('receiver', 'b', (2.1, -0.2, 0.1), 100.0)]
# a tilted wing hinged along its side a, and a flap hinged along its side b
WING = {'name': 'wing', 'size': [1.0, 3.0], 'axis': [1, 0, 0], 'normal': [0, 0.6, 0.8],
        'position': [2.0, 2.5, 0.3], 'mass': 12.0,
        'hinge': {'axis': [1, 0, 0], 'stiffness': 400.0, 'damping': 0.0, 'angle0': 0.2,
                  'rate0': -0.1}}
FLAP = {'name': 'flap', 'size': [2.0, 1.0], 'axis': [1, 0, 0], 'normal': [0, 1, 0],
        'position': [4.5, 0.3, 0.0], 'mass': 8.0,
        'hinge': {'axis': [0, 0, 1], 'stiffness': 150.0, 'damping': 0.0, 'angle0': -0.1,
                  'rate0': 0.3}}

TAB = {'name': 'tab', 'size': [1.0, 1.5], 'axis': [1, 0, 0], 'normal': [0, 0, 1],
       'position': [2.0, -2.0, 0.5], 'mass': 3.0,
       'hinge': {'axis': [-1, 0, 0], 'stiffness': 60.0, 'damping': 0.0, 'angle0': 0.05,
                 'rate0': 0.0}}


def _data(panels, rate=0.0, omega=(0.05, 0.2, -0.1)):
    return {
        'version': 1, 'name': 'hinge_test',
        'bodies': [{'name': n, 'mass': m, 'shape': {'type': 'box', 'size': list(s)},
                    'position': list(p)} for n, m, s, p in BODIES],
        'tanks': [{'name': n, 'body': b, 'position': list(p), 'capacity': 1000.0, 'fuel': f}
                  for n, b, p, f in TANKS],
        'transfer': {'from': 'donor', 'to': 'receiver', 'rate': rate, 'max_rate': 5.0},
        'attitude': {'frame': 'eci', 'angular_velocity': list(omega)}}


def _scenario(panels, rate=0.0, omega=(0.05, 0.2, -0.1), **hinge):
    data = _data(panels, rate, omega)
    data['bodies'][1]['panels'] = [
        dict(p, hinge=dict(p['hinge'], **hinge)) if 'hinge' in p else p for p in panels]
    return scenario_from_dict(data)


# ----------------------------------------------------------------- two-body Newton–Euler

def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _plate(panel):
    """(mass, central inertia at θ = 0, centroid, hinge axis, root) of a panel dict."""
    a, b = panel['size']
    n = np.array(panel['normal'], float) / np.linalg.norm(panel['normal'])
    u = np.array(panel['axis'], float)
    v = np.cross(n, u)
    m = panel['mass']
    j = m / 12.0 * (b * b * np.outer(u, u) + a * a * np.outer(v, v) + (a * a + b * b)
                    * np.outer(n, n))
    e = np.array(panel['hinge']['axis'], float)
    across = v if abs(e @ u) > 0.5 else u
    half = 0.5 * (b if abs(e @ u) > 0.5 else a)
    p = np.array(panel['position'], float)
    edges = [p + half * across, p - half * across]
    root = min(edges, key=lambda q: np.linalg.norm(q - np.array(BODIES[1][3])))
    return m, j, p, e, root


def _hub():
    """(mass, COM, central inertia) of everything but the panels: boxes and point tanks."""
    parts = [(m, np.array(p), m / 12.0 * np.diag([s[1] ** 2 + s[2] ** 2, s[0] ** 2 + s[2] ** 2,
                                                 s[0] ** 2 + s[1] ** 2]))
             for _, m, s, p in BODIES]
    parts += [(f, np.array(p), np.zeros((3, 3))) for _, _, p, f in TANKS]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * p for m, p, _ in parts) / mass
    inertia = sum(j + m * ((p - com) @ (p - com) * np.eye(3) - np.outer(p - com, p - com))
                  for m, p, j in parts)
    return mass, com, inertia


def _newton_euler(panels):
    """d/dt (ω, θ, θ̇) in hub axes from each body's own equations: unknowns the hub's COM
    acceleration A, ω̇, every θ̈, and per hinge the force F and moment N on the panel."""
    big_m, x_h, j_h = _hub()
    plates = [_plate(p) for p in panels]
    hinge = [(p['hinge']['stiffness'], p['hinge']['damping']) for p in panels]
    n = len(plates)

    def f(t, z):
        w, th, thd = z[:3], z[3:3 + n], z[3 + n:]
        size = 6 + 7 * n
        a, rhs = np.zeros((size, size)), np.zeros(size)
        F = [6 + n + 3 * i for i in range(n)]
        N = [6 + 4 * n + 3 * i for i in range(n)]
        a[0:3, 0:3] = big_m * np.eye(3)  # hub: M A = −Σ F
        a[3:6, 3:6] = j_h  # hub: J ω̇ + ω × J ω = Σ b × (−F) − N
        rhs[3:6] = -np.cross(w, j_h @ w)
        row = 6
        for i, ((m, j0, p0, e, root), (k, c)) in enumerate(zip(plates, hinge)):
            rot = Rotation.from_rotvec(th[i] * e).as_matrix()
            r = rot @ (p0 - root)
            j = rot @ j0 @ rot.T
            b = root - x_h
            d = b + r
            er = np.cross(e, r)
            a[0:3, F[i]:F[i] + 3] = np.eye(3)
            a[3:6, F[i]:F[i] + 3] = _skew(b)
            a[3:6, N[i]:N[i] + 3] = np.eye(3)
            # panel translation: m (A + ω̇ × d + θ̈ e×r) − F = −m (ω×(ω×d) + 2 ω×ḋ + θ̇² e×(e×r))
            a[row:row + 3, 0:3] = m * np.eye(3)
            a[row:row + 3, 3:6] = -m * _skew(d)
            a[row:row + 3, 6 + i] = m * er
            a[row:row + 3, F[i]:F[i] + 3] = -np.eye(3)
            rhs[row:row + 3] = -m * (np.cross(w, np.cross(w, d)) + 2.0 * thd[i] * np.cross(w, er)
                                     + thd[i] ** 2 * np.cross(e, er))
            # panel rotation: J (ω̇ + θ̈ e) + r × F − N = −J θ̇ ω×e − Ω × J Ω
            spin = w + thd[i] * e
            a[row + 3:row + 6, 3:6] = j
            a[row + 3:row + 6, 6 + i] = j @ e
            a[row + 3:row + 6, F[i]:F[i] + 3] = _skew(r)
            a[row + 3:row + 6, N[i]:N[i] + 3] = -np.eye(3)
            rhs[row + 3:row + 6] = -j @ (thd[i] * np.cross(w, e)) - np.cross(spin, j @ spin)
            # the hinge passes only its spring and damper's moment about e
            a[row + 6, N[i]:N[i] + 3] = e
            rhs[row + 6] = -k * th[i] - c * thd[i]
            row += 7
        u = np.linalg.solve(a, rhs)
        return np.concatenate([u[3:6], thd, u[6:6 + n]])
    return f


@pytest.mark.parametrize('panels', [[WING], [WING, FLAP], [WING, FLAP, TAB]],
                         ids=['one', 'two', 'three'])
def test_the_panels_on_a_spinning_hub_follow_the_two_body_newton_euler_equations(panels):
    """A tilted wing on its side a, a flap on its side b, a tab whose axis points the other
    way, on a tumbling hub, 30 s: ω and every angle and rate agree with the bodies' separate
    equations to 1e-8."""
    sim = Simulator(_scenario(panels))
    tr = sim.advance(30.0, 1.0, rtol=1e-12, atol=1e-14)
    n = len(panels)
    z0 = [0.05, 0.2, -0.1] + [p['hinge']['angle0'] for p in panels] + [
        p['hinge']['rate0'] for p in panels]
    ref = solve_ivp(_newton_euler(panels), (0.0, 30.0), z0, method='DOP853', rtol=1e-12,
                    atol=1e-14, t_eval=tr.t)
    np.testing.assert_allclose(tr.omega, ref.y[:3].T, atol=1e-9)
    np.testing.assert_allclose(tr.panel_angle, ref.y[3:3 + n].T, atol=1e-8)
    np.testing.assert_allclose(tr.panel_rate, ref.y[3 + n:].T, atol=1e-8)
    assert np.ptp(tr.panel_angle, axis=0).min() > 0.05  # they moved
    assert sim.panel_names == tuple(f'b.{p["name"]}' for p in panels)


# ------------------------------------------------------------------------- invariants

@pytest.mark.parametrize('step', [None, 0.01])
def test_angular_momentum_is_constant_with_the_panels_moving_and_propellant_flowing(step):
    """Torque-free, 2 kg/s flowing between tanks off the axis, the damped panels swinging:
    |H(t) − H(0)| / |H(0)| ≤ 1e-9, adaptive and RK4."""
    sim = Simulator(_scenario([WING, FLAP], rate=2.0, damping=3.0))
    tr = sim.advance(40.0, 0.5) if step is None else sim.run_fixed(40.0, step, 0.5)
    h = tr.angular_momentum
    assert np.abs(h - h[0]).max() / np.linalg.norm(h[0]) <= 1e-9
    assert tr.transferred[-1] == pytest.approx(80.0)
    assert np.ptp(tr.panel_angle, axis=0).min() > 0.05
    assert np.ptp(tr.com, axis=0).max() > 0.05  # the COM slid under the panels
    assert sim.line is not None  # the line carries momentum once the COM leaves it


def test_without_flow_the_swing_is_no_mass_flow_torque():
    sim = Simulator(_scenario([WING, FLAP], rate=0.0))
    tr = sim.advance(5.0, 0.5)
    assert np.abs(tr.panel_rate).max() > 0.1
    np.testing.assert_array_equal(tr.torques['mass_flow'], 0.0)


def _simpson(y, dt):
    """Cumulative integral of samples y at spacing dt at every second sample (Simpson)."""
    steps = dt / 3.0 * (y[:-2:2] + 4.0 * y[1:-1:2] + y[2::2])
    return np.concatenate([[0.0], np.cumsum(steps)])


def test_energy_rate_is_the_control_power_less_the_hinge_dampers_dissipation():
    """ṁ = 0, a constant control torque, damped hinges: E(t) − E(0) = ∫ (ω·τ − Σ c θ̇²) dt
    to 1e-7 of what was put in and taken out."""
    damping = (4.0, 2.5)
    panels = [dict(WING, hinge=dict(WING['hinge'], damping=damping[0])),
              dict(FLAP, hinge=dict(FLAP['hinge'], damping=damping[1]))]
    data = _data(panels)
    data['bodies'][1]['panels'] = panels
    sim = Simulator(scenario_from_dict(data))
    torque = np.array([0.3, -0.2, 0.5])
    sim.set_control_torque(torque)
    dt = 0.005
    tr = sim.advance(10.0, dt, rtol=1e-12, atol=1e-14)
    energy = tr.kinetic_energy + tr.potential_energy
    power = tr.omega @ torque - (tr.panel_rate ** 2) @ np.array(damping)
    expected = _simpson(power, dt)
    got = energy[::2] - energy[0]
    scale = _simpson(np.abs(power), dt)[-1]
    assert np.abs(got - expected).max() <= 1e-7 * scale
    assert _simpson((tr.panel_rate ** 2) @ np.array(damping), dt)[-1] > 0.05 * scale


def test_the_missions_flexible_wings_bend_near_half_a_hertz():
    """trmm_100_arrays_flex: each wing's held-base frequency √(k / (m b²/3)) / 2π is 0.5 Hz;
    the free stack's (wings and hub together, torque-free) is just above it."""
    scenario = load_scenario('trmm_100_arrays_flex')
    wings = scenario.bodies[1].panels
    for wing in wings:
        b = wing.size[1]
        f_held = math.sqrt(wing.hinge.stiffness / (wing.mass * b * b / 3.0)) / (2 * math.pi)
        assert f_held == pytest.approx(0.5, rel=1e-3)
    data = yaml.safe_load(scenario.text)
    for key in ('orbit', 'environment'):
        data.pop(key)
    data['attitude'] = {'frame': 'eci', 'angular_velocity': [0.0, 0.0, 0.0]}
    sim = Simulator(scenario_from_dict(data))
    tr = sim.advance(20.0, 0.01)
    y = tr.panel_angle[:, 0]
    k = np.flatnonzero(np.signbit(y[1:]) != np.signbit(y[:-1]))
    crossings = tr.t[k] - y[k] * (tr.t[k + 1] - tr.t[k]) / (y[k + 1] - y[k])
    frequency = 0.5 / np.mean(np.diff(crossings))
    assert 0.5 < frequency < 0.55


def _frequency(t, y):
    k = np.flatnonzero(np.signbit(y[1:]) != np.signbit(y[:-1]))
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return 0.5 / np.mean(np.diff(crossings))


def test_the_free_stack_frequency_that_sets_the_step_warning_is_the_one_the_run_shows():
    """A 10 kg hub carrying a 50 kg wing: the wing swings at 16 times its held-base frequency;
    hinge_modes predicts the measured one (1e-3), and that frequency sets the step warning."""
    from refuel_ros.dynamics.stack import hinge_modes, hinge_step_problem
    data = _data([])
    data['bodies'] = [{'name': 'a', 'mass': 5.0, 'shape': {'type': 'box', 'size': [0.5] * 3},
                       'position': [-0.25, 0, 0]},
                      {'name': 'b', 'mass': 5.0, 'shape': {'type': 'box', 'size': [0.5] * 3},
                       'position': [0.25, 0, 0], 'panels': [
                           {'name': 'wing', 'size': [1.0, 4.0], 'axis': [1, 0, 0],
                            'normal': [0, 0, 1], 'position': [0.25, 2.3, 0.0], 'mass': 50.0,
                            'hinge': {'axis': [1, 0, 0], 'stiffness': 3000.0,
                                      'angle0': 1e-4}}]}]
    data['tanks'] = [{'name': 'donor', 'body': 'a', 'position': [-0.25, 0, 0], 'capacity': 10.0,
                      'fuel': 5.0},
                     {'name': 'receiver', 'body': 'b', 'position': [0.25, 0, 0],
                      'capacity': 10.0, 'fuel': 0.0}]
    data['attitude']['angular_velocity'] = [0.0, 0.0, 0.0]
    scenario = scenario_from_dict(data)
    held = math.sqrt(3000.0 / (50.0 * 16.0 / 3.0)) / (2.0 * math.pi)
    (_, predicted, _), = hinge_modes(scenario)
    tr = Simulator(scenario).advance(2.0, 0.001, rtol=1e-12, atol=1e-16)
    assert predicted == pytest.approx(_frequency(tr.t, tr.panel_angle[:, 0]), rel=1e-3)
    assert predicted > 10.0 * held
    warned = hinge_step_problem(scenario, 0.02)
    assert f'swings at {predicted:.3g} Hz on the free stack and gets ' in warned
    assert hinge_step_problem(scenario, 0.05 / predicted) is None  # 20 steps a period


def test_a_line_on_the_axis_carries_momentum_once_the_panels_move_the_com_off_it():
    """Tanks and COM on the axis, the wings released at different angles (the COM leaves the
    axis): ω equals that of the same stack with the receiver 1e-9 m off the axis, whose line
    was always kept."""
    wing2 = dict(WING, name='wing2', position=[2.0, -2.5, -0.3], normal=[0, -0.6, -0.8],
                 hinge=dict(WING['hinge'], angle0=-0.1))  # WING turned 180° about x
    runs = []
    for offset in (0.0, 1e-9):
        data = _data([WING, wing2], rate=2.0, omega=(0.0, 0.0, 0.0))
        data['bodies'][1]['panels'] = [WING, wing2]
        data['tanks'][0]['position'] = [-1.2, 0.0, 0.0]
        data['tanks'][1]['position'] = [2.1, offset, 0.0]
        data['transfer']['line_mass'] = 0.0
        sim = Simulator(scenario_from_dict(data))
        runs.append(sim.advance(20.0, 1.0).omega)
        assert sim.line is not None
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-6, atol=1e-9)
    assert np.abs(runs[0]).max() > 1e-4


# ------------------------------------------------------------------ where the plates are

def test_drag_and_srp_act_on_the_plates_where_the_panel_has_turned():
    """In orbit, the wing at 0.4 rad and swinging, 2 kg/s flowing: the environment's forces
    and torques, and the flow's −İω, equal those of a rigid stack whose wing is placed, by
    scipy's Rotation, where the hinge turned it (the swing's own İ is not the flow's)."""
    angle = 0.4
    wing = dict(WING, hinge=dict(WING['hinge'], angle0=angle, rate0=0.3))
    orbit = {'orbit': {'altitude': 300e3, 'inclination_deg': 51.6},
             'attitude': {'frame': 'lvlh', 'euler_321_deg': [10.0, 20.0, 30.0],
                          'angular_velocity': [0.02, -0.05, 0.03]},
             'environment': {'gravity_gradient': False, 'drag': {'cd': 2.2}, 'srp': True,
                             'plume': False}}
    hinged = dict(_data([wing], rate=2.0), **orbit)
    hinged['bodies'][1]['panels'] = [wing]
    _, _, p, e, root = _plate(wing)
    rot = Rotation.from_rotvec(angle * e)
    placed = {k: v for k, v in wing.items() if k != 'hinge'}
    placed.update(position=(root + rot.apply(p - root)).tolist(),
                  normal=rot.apply(wing['normal']).tolist(), axis=rot.apply(wing['axis']).tolist())
    rigid = dict(_data([placed], rate=2.0), **orbit)
    rigid['bodies'][1]['panels'] = [placed]
    a, b = Simulator(scenario_from_dict(hinged)), Simulator(scenario_from_dict(rigid))
    sa, sb = a.sample(), b.sample()
    np.testing.assert_allclose(sa.com, sb.com, atol=1e-12)
    np.testing.assert_allclose(sa.inertia, sb.inertia, rtol=1e-12, atol=1e-9)
    assert np.linalg.norm(sb.torques['mass_flow']) > 1e-6
    np.testing.assert_allclose(sa.torques['mass_flow'], sb.torques['mass_flow'], rtol=1e-9,
                               atol=1e-15)
    for source in ('drag', 'srp'):
        assert np.linalg.norm(sa.torques[source]) > 0.0
        np.testing.assert_allclose(sa.torques[source], sb.torques[source], rtol=1e-9,
                                   atol=1e-18)
        np.testing.assert_allclose(sa.forces[source], sb.forces[source], rtol=1e-9, atol=1e-18)


def test_the_markers_draw_each_panel_where_its_hinge_turned_it():
    angle = 0.6
    wing = dict(WING, hinge=dict(WING['hinge'], angle0=angle, rate0=0.0))
    scenario = _scenario([wing, FLAP], omega=(0.0, 0.0, 0.0))
    sample = Simulator(scenario).sample()
    markers = [m for m in MarkerBuilder(types.message_classes(), scenario).markers(
        sample).markers if m.ns == 'panels']
    _, _, p, e, root = _plate(wing)
    rot = Rotation.from_rotvec(angle * e)
    where = root + rot.apply(p - root) - np.array(sample.com)  # eci = stack here
    got = markers[0].pose.position
    np.testing.assert_allclose([got.x, got.y, got.z], where, atol=1e-12)
    q = markers[0].pose.orientation
    frame = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    np.testing.assert_allclose(frame[:, 2], rot.apply(WING['normal']) / np.linalg.norm(
        WING['normal']), atol=1e-12)  # the plate's normal, turned
    np.testing.assert_allclose(frame[:, 0], rot.apply(WING['axis']), atol=1e-12)


def test_the_log_carries_the_hinge_states_as_joint_states(tmp_path):
    sim = Simulator(_scenario([WING, FLAP], rate=1.0, damping=2.0))
    tr = sim.advance(5.0, 0.5)
    write_trajectory(tmp_path / 'log', tr, sim.scenario)
    msgs = [m for _, _, m in BagReader(tmp_path / 'log').messages(['/' + PANELS])]
    assert len(msgs) == len(tr)
    assert list(msgs[-1].name) == ['b.wing', 'b.flap'] and msgs[-1].header.frame_id == 'stack'
    np.testing.assert_array_equal([m.position for m in msgs], tr.panel_angle)
    np.testing.assert_array_equal([m.velocity for m in msgs], tr.panel_rate)
    k = np.array([400.0, 150.0])
    np.testing.assert_allclose([m.effort for m in msgs],
                               -k * tr.panel_angle - 2.0 * tr.panel_rate, rtol=1e-12)


# --------------------------------------------------------------------------- bad input

@pytest.mark.parametrize('change, problem', [
    ({'axis': [0, 0.6, 0.8]}, 'hinge.axis: must run along side a'),  # the normal
    ({'axis': [1, 1, 0]}, 'must run along side a'),
    ({'stiffness': 0.0}, 'stiffness'),
    ({'stiffness': float('nan')}, 'finite'),
    ({'angle0': 2.0}, 'angle0'),
    ({'damping': -1.0}, 'damping'),
    ({'spring': 1.0}, 'unknown key'),
])
def test_bad_hinges_are_rejected_with_the_key(change, problem):
    wing = dict(WING, hinge=dict(WING['hinge'], **change))
    with pytest.raises(ScenarioError, match=problem):
        _scenario([wing])


def test_a_hinge_with_no_root_edge_and_hinges_with_slosh_are_refused():
    centred = dict(WING, position=[2.0, 0.0, 0.0], normal=[0, 0, 1])
    with pytest.raises(ScenarioError, match='both edges along the hinge are as near'):
        _scenario([centred])
    data = _data([WING])
    data['bodies'][1]['panels'] = [WING]
    data['tanks'][1]['slosh'] = {'mass_fraction': 0.3, 'frequency_hz': 0.2}
    with pytest.raises(ScenarioError, match='hinged panels .b.wing. with slosh masses'):
        scenario_from_dict(data)


@pytest.mark.parametrize('change, problem', [
    ({'stiffness': 1e9}, 'moves at .* Hz on the free stack .*at most 100 Hz'),
    ({'damping': 1e9}, 'damping ratio .*at most 100 Hz'),
])
def test_hinges_faster_than_steps_can_follow_are_refused(change, problem):
    with pytest.raises(ScenarioError, match=problem):
        _scenario([dict(WING, hinge=dict(WING['hinge'], **change))])


def test_hinges_with_plume_impingement_or_a_clashing_name_are_refused():
    data = dict(_data([WING]), orbit={'altitude': 400e3, 'inclination_deg': 51.6},
                environment={'gravity_gradient': False, 'plume': True},
                thrusters=[{'name': 'j1', 'body': 'a', 'position': [-1.0, 1.0, 0.0],
                            'direction': [0.0, 1.0, 0.0], 'thrust': 5.0,
                            'schedule': [[0.0, 100.0]]}])
    data['bodies'][1]['panels'] = [WING]
    with pytest.raises(ScenarioError, match='plume impingement .environment.plume.'):
        scenario_from_dict(data)
    data = _data([WING])
    data['bodies'][1]['panels'] = [WING]
    box = {'type': 'box', 'size': [0.5] * 3}
    data['bodies'].append({'name': 'b.wing', 'mass': 10.0, 'shape': box,
                           'position': [6.0, 0.0, 0.0]})
    with pytest.raises(ScenarioError, match="'b.wing' names both a body and a hinged panel"):
        scenario_from_dict(data)


def test_a_panel_swung_past_a_right_angle_stops_the_run_with_the_reason():
    sim = Simulator(_scenario([WING], omega=(0.0, 0.0, 0.0), stiffness=1e-3, rate0=2.0,
                              angle0=0.0))
    with pytest.raises(SimulationError, match="hinged panel 'b.wing' turned .* past ±π/2"):
        sim.advance(10.0, 0.1)
    assert abs(sim.part_state(sim.panels)[0]) <= math.pi / 2


@pytest.mark.ros
def test_sim_node_publishes_the_hinges_as_the_simulator_steps_them(harness):
    """sim_node on trmm_100_arrays_flex, 0.5 s flat out: refuel/panels holds every step, named,
    equal to a Simulator stepped alone, and the energy carries the hinge springs' label."""
    pytest.importorskip('rclpy')
    h = harness(scenario='trmm_100_arrays_flex', real_time_factor=0.0, duration_s=0.5)
    h.wait_for_discovery()
    h.spin_until(lambda: h.node.done and len(h.received['refuel/panels']) == 51)
    sim = Simulator(load_scenario('trmm_100_arrays_flex'))
    angles = []
    for _ in range(51):
        angles.append(sim.sample().panel_angle)
        sim.step(0.01)
    msgs = h.received['refuel/panels']
    assert list(msgs[0].name) == ['trmm.array_py', 'trmm.array_my']
    assert {m.header.frame_id for m in msgs} == {'stack'}
    np.testing.assert_array_equal([tuple(m.position) for m in msgs], angles)
    assert h.received['refuel/energy'][0].layout.dim[0].label.endswith(
        'spring_potential_energy_j')
