"""config/foxglove_layout.json as Foxglove reads it (keys checked against Foxglove Studio's
open-source code, Lichtblick packages/suite-base: PANEL_TITLE_CONFIG_KEY, PlotConfig,
DiagnosticSummary/DiagnosticStatusPanel configs, the 3D RendererConfig): every panel's topic
and field path exists in what sim_node publishes, with the type the panel needs."""
import json
import re

import pytest

from refuel_ros.environment.model import SOURCES
from refuel_ros.log import types
from refuel_ros.markers import FRAME, MARKERS, MARKERS_TYPE
from refuel_ros.messages import DIAGNOSTICS, DIAGNOSTICS_TYPE, output_topics
from refuel_ros.resources import config_path

PUBLISHED = {'/' + t.lstrip('/'): msgtype for t, msgtype in output_topics(
    ('mass_flow', 'control', 'total') + SOURCES).items()}
PUBLISHED.update({'/' + MARKERS: MARKERS_TYPE, DIAGNOSTICS: DIAGNOSTICS_TYPE})
PANEL_TYPES = {'Plot', 'DiagnosticSummary', 'DiagnosticStatusPanel', '3D'}


@pytest.fixture(scope='module')
def layout():
    return json.loads(config_path('foxglove_layout.json').read_text())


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
    assert len(plots) == 6
    for config in plots:
        for path in config['paths']:
            topic, fields = re.match(r'^(/[a-zA-Z0-9_/-]+?)((?:\.[a-z_0-9]+(?:\[\d+\])?)+)$',
                                     path['value']).groups()
            assert topic in PUBLISHED, path['value']
            assert _resolve(PUBLISHED[topic], fields) in ('float64', 'float32'), path['value']
            assert path['enabled'] is True  # Foxglove skips a series without it
            # receive (log) time: x starts at 0 in sim-time and wall-clock logs alike;
            # header stamps are sim time, which a wall-clock recorder log does not start at
            assert path['timestampMethod'] == 'receiveTime'
        assert config['xAxisVal'] == 'timestamp'


def test_titles_use_the_key_foxglove_reads(layout):
    for pid, config in layout['configById'].items():
        assert pid.split('!')[0] in PANEL_TYPES, pid
        assert 'title' not in config
        assert isinstance(config['foxglovePanelTitle'], str) and config['foxglovePanelTitle']


def test_diagnostics_and_3d_panels_point_at_what_sim_node_publishes(layout):
    panels = layout['configById']
    for pid in ('DiagnosticSummary!diag', 'DiagnosticStatusPanel!diag'):
        assert PUBLISHED[panels[pid]['topicToRender']] == 'diagnostic_msgs/msg/DiagnosticArray'
    three_d = panels['3D!stack']
    assert three_d['topics'] == {'/' + MARKERS: {'visible': True}}  # subscribed only if true
    assert PUBLISHED['/' + MARKERS] == 'visualization_msgs/msg/MarkerArray'
    assert three_d['followTf'] == FRAME  # the frame every marker is in (no TF needed)


def test_the_mosaic_holds_every_panel_once(layout):
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(
            node['second'])
    assert sorted(leaves(layout['layout'])) == sorted(layout['configById'])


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
