"""Foxglove / Lichtblick layouts for a scenario's topics: ``refuel layout``, the file
``refuel simulate --out`` writes beside its log, and config/foxglove_layout*.json.

One layout per scenario because the 3D camera must frame the stack: its distance follows the
stack's size (markers.extent), 3 m Orbital Express to 25 m Centaur. The panels are those of
the topics the scenario has: a GNC tab (wheels, IMU, star tracker, thrusters, control
effort) only when it has them, and a Diagnostics tab with every value of a status. Written
for both viewers: every title under both keys (Lichtblick reads ``lichtblickPanelTitle``,
Foxglove ``foxglovePanelTitle``); legends at the
plot's left, never over a curve; the flow rate on its own axis; Euler angles in degrees.
No ROS import.
"""
import json

from .environment.model import SOURCES
from .markers import FRAME, MARKERS, extent
from .messages import (
    ANGULAR_MOMENTUM, ANGULAR_VELOCITY, DIAGNOSTICS, EULER, IMU, MASS_PROPERTIES, STAR_TRACKER,
    PANELS, TORQUE_PREFIX, TRANSFER, WHEELS)

CAMERA_DISTANCE = 3.6  # of the extent: the stack and its legend fill the 3D panel
TORQUE_AXIS = 'y'  # pitch: the axis gravity gradient and the line's lever arms load most
LEGEND_WIDTH_PX = 150  # a legend beside a wide plot: the longest source name fits
NARROW_LEGEND_PX = 135  # beside the plots of the right-hand column


def _title(text):
    return {'foxglovePanelTitle': text, 'lichtblickPanelTitle': text}


def _plot(title, series, legend_px=LEGEND_WIDTH_PX):
    """A Plot panel config: series [(message path, label)], x = log time."""
    return dict(_title(title), paths=[
        {'value': path, 'enabled': True, 'timestampMethod': 'receiveTime', 'label': label}
        for path, label in series],
        showXAxisLabels=True, showYAxisLabels=True, showLegend=True, legendDisplay='left',
        sidebarDimension=legend_px, isSynced=True, xAxisVal='timestamp')


def _topic(name):
    return '/' + name.lstrip('/')


def _xyz(topic, field, names):
    return [(f'{_topic(topic)}.{field}.{a}', n) for a, n in zip('xyz', names)]


def _split(direction, first, second, percent=50):
    return {'direction': direction, 'first': first, 'second': second,
            'splitPercentage': percent}


def _column(*panels, shares=None):
    """Panels stacked top to bottom: equal heights, or in proportion to shares."""
    shares = list(shares or [1.0] * len(panels))
    node = panels[-1]
    for k in range(len(panels) - 2, -1, -1):
        node = _split('column', panels[k], node, round(100.0 * shares[k] / sum(shares[k:]), 3))
    return node


def _three_d(scenario):
    distance = CAMERA_DISTANCE * extent(scenario)
    return dict(_title('Stack: eci axes at the COM; ω red, H green, τ blue (log length)'),
                followTf=FRAME, followMode='follow-position',
                cameraState={'distance': round(distance, 3), 'perspective': True, 'phi': 60,
                             'thetaOffset': 45, 'target': [0, 0, 0],
                             'targetOffset': [0, 0, 0], 'targetOrientation': [0, 0, 0, 1],
                             'fovy': 45, 'near': round(distance / 1000, 6),
                             'far': round(distance * 100, 3)},
                # TF not preloaded: the markers are in eci, the root, and need none; with
                # preloading a trmm_100 log took 190 s to load, 153 s without (docs/viewer.md)
                scene={'transforms': {'showLabel': False, 'axisScale': 0.3,
                                      'enablePreloading': False}},
                transforms={}, topics={_topic(MARKERS): {'visible': True}}, layers={})


OFFLINE_STATUS = 'refuel_ros: refuel simulate'  # the status name of offline logs
LIVE_STATUS = 'refuel_ros: /sim_node'  # sim_node's, by its default name


def _diagnostics(scenario, status):
    """The summary (all statuses) and the detail of this run's status, picked already."""
    return {
        'DiagnosticSummary!diag': dict(
            _title('Diagnostics now (OK / WARN / ERROR)'), topicToRender=DIAGNOSTICS,
            minLevel=0, pinnedIds=[], hardwareIdFilter='', sortByLevel=True),
        'DiagnosticSummary!all': dict(
            _title('Diagnostics now: pick a status for its values'), topicToRender=DIAGNOSTICS,
            minLevel=0, pinnedIds=[], hardwareIdFilter='', sortByLevel=True),
        'DiagnosticStatusPanel!diag': dict(
            _title('Diagnostics detail: every value of the status picked'),
            topicToRender=DIAGNOSTICS, selectedHardwareId=scenario.name, selectedName=status)}


def _stack_tab(scenario, torque_sources, status):
    ordered = sorted(torque_sources, key=lambda s: s != 'total')  # the sum first
    torques = [(f'{_topic(TORQUE_PREFIX + s)}.wrench.torque.{TORQUE_AXIS}', s)
               for s in ordered]
    euler = [(f'{path}.@rad2deg', label) for path, label in
             _xyz(EULER, 'vector', ('roll', 'pitch', 'yaw'))]
    tr = scenario.transfer
    narrow = NARROW_LEGEND_PX
    panels = {
        'Plot!euler': _plot('Euler 3-2-1 of stack w.r.t. lvlh or eci (its frame_id), deg, '
                            'continuous', euler),
        'Plot!rates': _plot('Angular velocity of stack w.r.t. eci, stack axes, rad/s',
                            _xyz(ANGULAR_VELOCITY, 'vector', ('ω_x', 'ω_y', 'ω_z'))),
        'Plot!torques': _plot(f'Torque about the COM by source, stack {TORQUE_AXIS}, N·m',
                              torques),
        'Plot!momentum': _plot('Angular momentum about the COM, eci, N·m·s',
                               _xyz(ANGULAR_MOMENTUM, 'vector', ('H_x', 'H_y', 'H_z'))),
        'Plot!mass': _plot('Inertia about the COM, stack, kg·m²', [
            (f'{_topic(MASS_PROPERTIES)}.inertia.i{a}{a}', f'I{a}{a}') for a in 'xyz'], narrow),
        'Plot!com': _plot('Centre of mass, stack, m',
                          _xyz(MASS_PROPERTIES, 'inertia.com', ('x', 'y', 'z')), narrow),
        'Plot!fuel': _plot('Propellant, kg', [
            (f'{_topic(TRANSFER)}.data[0]', tr.source), (f'{_topic(TRANSFER)}.data[1]', tr.target),
            (f'{_topic(TRANSFER)}.data[3]', 'moved')], narrow),
        'Plot!flow': _plot('Flow rate, kg/s', [(f'{_topic(TRANSFER)}.data[2]', 'ṁ')], narrow),
        '3D!stack': _three_d(scenario),
    }
    panels.update(_diagnostics(scenario, status))
    left = _column('Plot!euler', 'Plot!rates', 'Plot!torques', 'Plot!momentum',
                   shares=(22, 22, 34, 22))
    plots = _split('row', _column('Plot!mass', 'Plot!com'), _column('Plot!fuel', 'Plot!flow'))
    right = _column('3D!stack', 'DiagnosticSummary!diag', plots, shares=(44, 8, 48))
    detail = _split('row', 'DiagnosticSummary!all', 'DiagnosticStatusPanel!diag', 35)
    return panels, _split('row', left, right, 48), detail


def _gnc_tab(scenario, torque_sources):
    """Wheels, sensors, thrusters and control effort: only what the scenario has."""
    panels, order = {}, []
    wheels = [w.name for w in scenario.wheels]
    if wheels:
        panels['Plot!wheel_speed'] = _plot('Wheel speeds, rad/s (refuel/wheels)', [
            (f'{_topic(WHEELS)}.velocity[{i}]', n) for i, n in enumerate(wheels)])
        panels['Plot!wheel_torque'] = _plot('Wheel motor torques, N·m (refuel/wheels)', [
            (f'{_topic(WHEELS)}.effort[{i}]', n) for i, n in enumerate(wheels)])
        order += ['Plot!wheel_speed', 'Plot!wheel_torque']
    if scenario.sensors.imu is not None:
        panels['Plot!imu'] = _plot('IMU rate, sensor axes, rad/s (refuel/imu)',
                                   _xyz(IMU, 'angular_velocity', ('g_x', 'g_y', 'g_z')))
        order.append('Plot!imu')
    if scenario.sensors.star_tracker is not None:
        quaternion = [(f'{_topic(STAR_TRACKER)}.orientation.{a}', f'q_{a}') for a in 'xyzw']
        panels['Plot!tracker'] = _plot('Star tracker quaternion, eci to sensor '
                                       '(refuel/star_tracker)', quaternion)
        order.append('Plot!tracker')
    if not order and 'thrusters' not in torque_sources:
        return {}, None  # no GNC hardware: the control torque is on the Stack tab's plot
    effort = [s for s in ('control', 'thrusters', 'jet_damping', 'wheels') if s in
              torque_sources]
    for source in effort:
        pid = f'Plot!torque_{source}'
        panels[pid] = _plot(f'{source} torque about the COM, stack axes, N·m',
                            _xyz(TORQUE_PREFIX + source, 'wrench.torque',
                                 ('τ_x', 'τ_y', 'τ_z')))
        order.append(pid)
    if not order:
        return {}, None
    half = (len(order) + 1) // 2
    left, right = _column(*order[:half]), _column(*order[half:]) if order[half:] else None
    return panels, left if right is None else _split('row', left, right, 50)


def _structure_tab(scenario):
    """Hinged panels: angle and the hinge's torque, per panel; None without any."""
    names = [f'{b.name}.{p.name}' for b in scenario.bodies for p in b.panels if p.hinge]
    if not names:
        return {}, None
    panels = {'Plot!panel_angle': _plot('Hinged panel angles, rad (refuel/panels)', [
        (f'{_topic(PANELS)}.position[{i}]', n) for i, n in enumerate(names)]),
        'Plot!panel_torque': _plot('Hinge spring and damper torques, N·m (refuel/panels)', [
            (f'{_topic(PANELS)}.effort[{i}]', n) for i, n in enumerate(names)])}
    return panels, _column('Plot!panel_angle', 'Plot!panel_torque')


def layout(scenario, torque_sources=None, status=OFFLINE_STATUS):
    """The layout dict for scenario; torque_sources: the refuel/torque/* names its runs
    publish (by default every source a scenario may have); status: the /diagnostics status
    name the detail panel shows (an offline log's, or sim_node's: LIVE_STATUS)."""
    sources = list(torque_sources) if torque_sources is not None else [
        'total', 'mass_flow', 'control', *SOURCES]
    panels, stack, diagnostics = _stack_tab(scenario, sources, status)
    gnc_panels, gnc = _gnc_tab(scenario, sources)
    tabs = [{'title': 'Stack', 'layout': stack}]
    if gnc is not None:
        panels.update(gnc_panels)
        tabs.append({'title': 'GNC', 'layout': gnc})
    structure_panels, structure = _structure_tab(scenario)
    if structure is not None:
        panels.update(structure_panels)
        tabs.append({'title': 'Structure', 'layout': structure})
    tabs.append({'title': 'Diagnostics', 'layout': diagnostics})
    panels['Tab!main'] = {'activeTabIdx': 0, 'tabs': tabs}
    return {'configById': panels, 'globalVariables': {}, 'userNodes': {},
            'linkedGlobalVariables': [],
            'playbackConfig': {'speed': 1, 'messageOrder': 'receiveTime'},
            'layout': 'Tab!main'}


def text(scenario, torque_sources=None, status=OFFLINE_STATUS):
    """The layout as the JSON text a viewer imports."""
    return json.dumps(layout(scenario, torque_sources, status), indent=2,
                      ensure_ascii=False) + '\n'


def config_layouts():
    """{file name in config/: text}: the layouts the package installs, for a live sim_node
    of the default scenario and of the GNC case (test_foxglove_layout checks the files are
    these)."""
    from .scenario import load_scenario
    gnc = load_scenario('oe_astro_nextsat_gnc')
    gnc_sources = ['total', 'mass_flow', 'control', 'gravity_gradient', 'drag', 'srp',
                   'thrusters', 'jet_damping']
    return {'foxglove_layout.json': text(load_scenario('oe_astro_nextsat'), status=LIVE_STATUS),
            'foxglove_layout_gnc.json': text(gnc, gnc_sources, LIVE_STATUS)}
