"""The layouts (refuel_ros/layout.py; config/foxglove_layout*.json) as Foxglove and Lichtblick
read them (keys checked against Lichtblick's source, packages/suite-base: PANEL_TITLE_CONFIG_KEY
in util/layout.ts, PlotConfig and PlotLegend, the Tab panel's config, DiagnosticSummary and
DiagnosticStatusPanel configs, the 3D RendererConfig): every panel's topic and field path
exists in what sim_node publishes, with the type the panel needs. How they look was checked in
a real browser (tools/viewer/screenshots.mjs), not here."""
import json
import re

import pytest

from refuel_ros.environment.model import SOURCES
from refuel_ros.log import types
from refuel_ros.markers import FRAME, MARKERS, MARKERS_TYPE
from refuel_ros.messages import DIAGNOSTICS, DIAGNOSTICS_TYPE, output_topics
from refuel_ros.resources import config_path

PUBLISHED = {'/' + t.lstrip('/'): msgtype for t, msgtype in output_topics(
    ('mass_flow', 'control', 'total', 'thrusters', 'jet_damping') + SOURCES, wheels=True)
    .items()}
PUBLISHED.update({'/' + MARKERS: MARKERS_TYPE, DIAGNOSTICS: DIAGNOSTICS_TYPE,
                  '/refuel/imu': 'sensor_msgs/msg/Imu',
                  '/refuel/star_tracker': 'sensor_msgs/msg/Imu'})
PANEL_TYPES = {'Plot', 'DiagnosticSummary', 'DiagnosticStatusPanel', '3D', 'Tab'}
FILES = ('foxglove_layout.json', 'foxglove_layout_gnc.json')


@pytest.fixture(scope='module', params=FILES)
def layout(request):
    return json.loads(config_path(request.param).read_text())


def test_the_installed_layouts_are_the_generated_ones():
    from refuel_ros.layout import config_layouts
    for name, text in config_layouts().items():
        assert config_path(name).read_text() == text, f'config/{name}: regenerate it'


def _resolve(msgtype, fields):
    """Follow '.a.b[0].c' through the type's definition; return the leaf's base type."""
    from rosbags.typesys.store import Nodetype
    kind, detail = 2, msgtype  # Nodetype.NAME
    for name, index in re.findall(r'\.([a-z_0-9]+)(\[\d+\])?', fields):
        assert kind == Nodetype.NAME, (msgtype, fields)
        defs = dict(types.typestore().fielddefs[detail][1])
        assert name in defs, f'{msgtype} has no field {name}'
        kind, detail = defs[name]
        if index:
            assert kind in (Nodetype.ARRAY, Nodetype.SEQUENCE), (msgtype, name)
            (kind, detail), _ = detail
    assert kind == Nodetype.BASE, f'{msgtype}{fields} is not a number'
    return detail[0]


def test_every_plot_path_is_a_published_number(layout):
    plots = [c for pid, c in layout['configById'].items() if pid.startswith('Plot!')]
    assert len(plots) >= 8
    for config in plots:
        assert config['legendDisplay'] == 'left'  # beside the plot, never over a curve
        for path in config['paths']:
            value = path['value'].removesuffix('.@rad2deg')  # a Lichtblick/Foxglove modifier
            topic, fields = re.match(r'^(/[a-zA-Z0-9_/-]+?)((?:\.[a-z_0-9]+(?:\[\d+\])?)+)$',
                                     value).groups()
            assert topic in PUBLISHED, path['value']
            assert _resolve(PUBLISHED[topic], fields) in ('float64', 'float32'), path['value']
            assert path['enabled'] is True  # Foxglove skips a series without it
            # receive (log) time: x starts at 0 in sim-time and wall-clock logs alike;
            # header stamps are sim time, which a wall-clock recorder log does not start at
            assert path['timestampMethod'] == 'receiveTime'
        assert config['xAxisVal'] == 'timestamp'


def test_titles_use_the_keys_both_viewers_read(layout):
    for pid, config in layout['configById'].items():
        assert pid.split('!')[0] in PANEL_TYPES, pid
        if pid.startswith('Tab!'):
            continue
        assert 'title' not in config
        assert isinstance(config['foxglovePanelTitle'], str) and config['foxglovePanelTitle']
        assert config['lichtblickPanelTitle'] == config['foxglovePanelTitle']


def test_the_flow_rate_has_its_own_axis_and_euler_angles_read_in_degrees(layout):
    panels = layout['configById']
    assert [p['value'] for p in panels['Plot!flow']['paths']] == ['/refuel/transfer.data[2]']
    assert all('data[2]' not in p['value'] for p in panels['Plot!fuel']['paths'])
    assert all(p['value'].endswith('.@rad2deg') for p in panels['Plot!euler']['paths'])


def test_the_camera_distance_follows_the_stack(tmp_path):
    from refuel_ros.layout import CAMERA_DISTANCE, layout as build
    from refuel_ros.markers import extent
    from refuel_ros.scenario import load_scenario
    distances = {}
    for name in ('oe_astro_nextsat', 'trmm_100_arrays', 'centaur_10_slosh'):
        scenario = load_scenario(name)
        camera = build(scenario)['configById']['3D!stack']['cameraState']
        assert camera['distance'] == pytest.approx(CAMERA_DISTANCE * extent(scenario), 1e-3)
        distances[name] = camera['distance']
    assert distances['oe_astro_nextsat'] < distances['trmm_100_arrays'] < \
        distances['centaur_10_slosh']


def test_the_gnc_tab_holds_what_the_scenario_has():
    from refuel_ros.layout import layout as build
    from refuel_ros.scenario import load_scenario
    gnc = build(load_scenario('oe_astro_nextsat_gnc'),
                ['total', 'control', 'thrusters', 'jet_damping'])
    tabs = [t['title'] for t in gnc['configById']['Tab!main']['tabs']]
    assert tabs == ['Stack', 'GNC', 'Diagnostics']
    for pid in ('Plot!wheel_speed', 'Plot!imu', 'Plot!tracker', 'Plot!torque_thrusters',
                'Plot!torque_jet_damping'):
        assert pid in gnc['configById']
    plain = build(load_scenario('trmm_100'), ['total', 'mass_flow'])
    tabs = [t['title'] for t in plain['configById']['Tab!main']['tabs']]
    assert tabs == ['Stack', 'Diagnostics']


def test_diagnostics_and_3d_panels_point_at_what_sim_node_publishes(layout):
    panels = layout['configById']
    for pid in ('DiagnosticSummary!diag', 'DiagnosticStatusPanel!diag'):
        assert PUBLISHED[panels[pid]['topicToRender']] == 'diagnostic_msgs/msg/DiagnosticArray'
    three_d = panels['3D!stack']
    assert three_d['topics'] == {'/' + MARKERS: {'visible': True}}  # subscribed only if true
    assert PUBLISHED['/' + MARKERS] == 'visualization_msgs/msg/MarkerArray'
    assert three_d['followTf'] == FRAME  # the frame every marker is in (and /tf's root)


def test_the_mosaic_holds_every_panel_once(layout):
    panels = layout['configById']

    def leaves(node):
        if isinstance(node, str):
            tabs = panels[node]['tabs'] if node.startswith('Tab!') else []
            return [node] + [leaf for tab in tabs for leaf in leaves(tab['layout'])]
        return leaves(node['first']) + leaves(node['second'])
    assert sorted(leaves(layout['layout'])) == sorted(panels)


def test_receive_time_starts_at_zero_in_an_offline_log(tmp_path):
    """Foxglove's x = receive time - the log's first message time: 0 at the first sample."""
    from refuel_ros.simulation import Simulator
    from refuel_ros.log import BagReader, write_trajectory
    from refuel_ros.scenario import load_scenario
    scenario = load_scenario('oe_astro_nextsat')
    write_trajectory(tmp_path / 'x', Simulator(scenario).advance(5.0, 1.0), scenario)
    bag = BagReader(tmp_path / 'x')
    start = min(t for _, t, _ in bag.raw_messages())
    for topic in ('/refuel/euler_321', '/refuel/transfer', '/refuel/angular_velocity'):
        assert min(t for _, t, _ in bag.raw_messages([topic])) - start == 0


def test_simulate_writes_the_logs_layout_and_refuel_layout_makes_the_same(tmp_path, capsys):
    from refuel_ros.cli import main
    log = tmp_path / 'oe'
    assert main(['simulate', 'oe_astro_nextsat_gnc', '--duration', '20', '--out',
                 str(log)]) == 0
    beside = json.loads((log / 'foxglove_layout.json').read_text())
    assert main(['layout', str(log), '--out', str(tmp_path / 'again.json')]) == 0
    assert json.loads((tmp_path / 'again.json').read_text()) == beside
    torques = {p['label'] for p in beside['configById']['Plot!torques']['paths']}
    from refuel_ros.log import BagReader
    assert torques == {t.split('/')[-1] for t in BagReader(log).topics
                       if t.startswith('/refuel/torque/')}
    detail = beside['configById']['DiagnosticStatusPanel!diag']
    assert (detail['selectedHardwareId'], detail['selectedName']) == (
        'oe_astro_nextsat_gnc', 'refuel_ros: refuel simulate')
    capsys.readouterr()
    assert main(['layout', str(log), '--out', str(tmp_path / 'again.json')]) == 2
    assert 'already exists' in capsys.readouterr().err
