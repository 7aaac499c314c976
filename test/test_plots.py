"""Plots a spacecraft engineer would show: round-off is said, not magnified; equal curves are
named as such; Euler angles are wrapped and their frame named; compare covers the overlap;
a recorder log (wall-clock log times) plots on its stamps' time base."""
import numpy as np
import pytest

from refuel_ros.analysis.arrays import load_log
from refuel_ros.analysis.plots import (
    Figure, Panel, Series, compare_figures, run_figures, tidy, wrap_deg)
from refuel_ros.cli import main
from refuel_ros.simulation import Simulator
from refuel_ros.log import BagWriter, types, write_trajectory
from refuel_ros.scenario import load_scenario

from helpers import mission


def test_round_off_axes_say_so_and_are_not_magnified():
    t = np.linspace(0.0, 10.0, 50)
    figure = tidy(Figure('w', 'w', [
        Panel('wx', [Series('wx', t, 1e-19 * np.sin(t))]),
        Panel('wy', [Series('wy', t, 0.01 + 0.001 * np.sin(t))]),
        Panel('m', [Series('m', t, 0.01 + 1e-14 * np.sin(7 * t))])]))
    wx, wy, m = figure.panels
    assert wx.note.startswith('round-off only')
    assert wx.ylim == pytest.approx((-0.011, 0.011), rel=1e-3)  # the signal's scale
    assert wy.note == '' and wy.ylim is None
    assert m.note.startswith('constant 0.01') and m.ylim[1] - m.ylim[0] > 1e-6


def test_values_left_out_are_counted_but_gaps_left_on_purpose_are_not():
    """A log's inf and 1e308 are not drawn and the panel says how many; the study's gaps
    (a zero magnitude left off a log axis as NaN, Series.gaps) are not "values left out"."""
    t = np.arange(6.0)
    y = np.array([1.0, np.inf, 1e308, np.nan, 2.0, 3.0])
    data, gaps = tidy(Figure('f', 'f', [Panel('a', [Series('a', t, y.copy())]),
                                        Panel('b', [Series('b', t, y.copy(), gaps=True)])])).panels
    assert data.note.startswith('3 values non-finite or beyond')
    assert gaps.note.startswith('2 values non-finite or beyond')
    clean = tidy(Figure('g', 'g', [Panel('c', [Series('c', t, np.where(t == 3, np.nan, t + 1),
                                                      gaps=True)])])).panels[0]
    assert clean.note == '' and np.isnan(clean.series[0].y[3])


def test_equal_curves_are_drawn_once_and_labelled_equal():
    scenario = mission('trmm_100')  # no environment: total = mass_flow + control (zero)
    tr = Simulator(scenario).advance(200.0, 10.0)
    with_log = {}
    from refuel_ros.log import write_trajectory as write
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        write(Path(tmp) / 'x', tr, scenario)
        with_log = load_log(Path(tmp) / 'x')
    torques = next(f for f in run_figures(with_log) if f.name == 'torques')
    tidy(torques)
    labels = [s.label for s in torques.panels[1].series]
    assert 'mass_flow = total' in labels  # τy: one curve, both names
    assert 'control' in labels


def test_euler_angles_are_wrapped_and_their_frame_named(tmp_path):
    assert list(wrap_deg(np.array([180.0, 181.0, -180.0, 540.0, -190.0]))) == \
        [180.0, -179.0, 180.0, 180.0, 170.0]
    scenario = load_scenario('oe_astro_nextsat')
    tr = Simulator(scenario).advance(600.0, 5.0)
    write_trajectory(tmp_path / 'oe', tr, scenario)
    orientation = next(f for f in run_figures(load_log(tmp_path / 'oe'))
                       if f.name == 'orientation')
    assert orientation.title.endswith('w.r.t. lvlh')
    for panel in orientation.panels:
        y = panel.series[0].y
        assert np.all((y > -180.0) & (y <= 180.0))
    np.testing.assert_allclose(orientation.panels[0].series[0].y,
                               wrap_deg(np.degrees(tr.euler_321[:, 0])), rtol=1e-12)


def test_compare_covers_the_overlap_only_and_says_so(tmp_path, capsys):
    scenario = load_scenario('oe_astro_nextsat')
    short, long_ = tmp_path / 'short', tmp_path / 'long'
    write_trajectory(short, Simulator(scenario).advance(20.0, 1.0), scenario)
    write_trajectory(long_, Simulator(scenario).advance(60.0, 1.0), scenario)
    figures = {f.name: f for f in compare_figures(load_log(long_), load_log(short))}
    delta = figures['compare_angular_velocity'].panels[0].series[0]
    assert delta.t[0] == 0.0 and delta.t[-1] == 20.0  # not held out to 60 s
    assert '0 to 20 s' in figures['compare_angular_velocity'].title
    # the same run, but adaptive steps chosen for a 20 s and a 60 s end: round-off apart
    assert np.max(np.abs(delta.y)) < 1e-15
    tidy(figures['compare_angular_velocity'])
    assert all(p.note.startswith(('round-off only', 'zero'))
               for p in figures['compare_angular_velocity'].panels)
    assert main(['compare', str(long_), str(short), '--out', str(tmp_path / 'c')]) == 0
    out = capsys.readouterr().out
    assert 'compared over t = 0 to 20 s' in out and 'A: 0 to 60 s, B: 0 to 20 s' in out


def test_a_recorder_log_plots_on_one_time_base(tmp_path):
    """Wall-clock log and publish times (as recorder_node writes them; the first 20 steps
    arrive in one burst, as a transient-local history does): the header-less transfer topic
    is put on the stamps' sim time, not on 1.8e9 s of wall clock."""
    classes = types.message_classes()
    wall0 = 1_797_000_000_000_000_000
    with BagWriter(tmp_path / 'rec') as bag:
        bag.add_topic('/refuel/angular_velocity', 'geometry_msgs/msg/Vector3Stamped')
        bag.add_topic('/refuel/transfer', 'std_msgs/msg/Float64MultiArray')
        for k in range(50):
            stamp = k * 10_000_000
            sent = wall0 + 3 * stamp + (k % 7) * 100_000  # slower than real time, jitter
            received = max(sent, wall0 + 600_000_000) + 50_000  # 0-19 held, then a burst
            msg = classes['geometry_msgs/msg/Vector3Stamped'](
                header=classes['std_msgs/msg/Header'](stamp=classes[
                    'builtin_interfaces/msg/Time'](sec=0, nanosec=stamp), frame_id='stack'),
                vector=classes['geometry_msgs/msg/Vector3'](x=0.0, y=float(k), z=0.0))
            bag.write('/refuel/angular_velocity', received,
                      types.serialize(msg, 'geometry_msgs/msg/Vector3Stamped'), publish_ns=sent)
            transfer = classes['std_msgs/msg/Float64MultiArray'](
                layout=classes['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0),
                data=np.array([float(k)]))
            bag.write('/refuel/transfer', received + 40_000,
                      types.serialize(transfer, 'std_msgs/msg/Float64MultiArray'),
                      publish_ns=sent + 20_000)
    arrays = load_log(tmp_path / 'rec')
    rate, transfer = arrays['/refuel/angular_velocity'], arrays['/refuel/transfer']
    np.testing.assert_allclose(transfer.t, rate.t, atol=1e-12)
    np.testing.assert_array_equal(transfer.fields['data'][:, 0], rate.fields['vector'][:, 1])


@pytest.mark.parametrize('name', ['trmm_100', 'centaur_10'])
def test_plot_command_draws_every_figure(name, tmp_path):
    pytest.importorskip('matplotlib')
    scenario = load_scenario(name)
    write_trajectory(tmp_path / 'x', Simulator(scenario).advance(100.0, 5.0), scenario)
    assert main(['plot', str(tmp_path / 'x')]) == 0
    assert len(list((tmp_path / 'x' / 'plots').glob('*.png'))) == 6


def test_no_label_is_cut_off_the_saved_image(tmp_path):
    """Issue 25: the ωz axis label of angular_velocity.png was clipped. Long tick labels
    (many digits, as a slow drift has) widen the panels' left margin; every text of the
    figure must lie inside the saved area."""
    pytest.importorskip('matplotlib')
    from matplotlib.transforms import Bbox
    from refuel_ros.analysis.plots import draw
    t = np.linspace(0.0, 3000.0, 500)
    figure = Figure('drift', 'Angular velocity, stack axes', [
        Panel(f'{axis} (rad/s)', [Series('ω', t, 0.0049970123 + 1e-9 * np.sin(t))])
        for axis in ('ωx', 'ωy', 'ωz')])
    fig = draw(figure)
    renderer = fig.canvas.get_renderer()
    saved = fig.get_tightbbox(renderer).padded(0.1)  # what savefig(bbox_inches='tight') keeps
    texts = [t for ax in fig.axes for t in (ax.yaxis.label, *ax.get_yticklabels())
             if t.get_text()]
    assert texts
    for text in texts:
        box = Bbox(fig.dpi_scale_trans.inverted().transform(text.get_window_extent(renderer)))
        assert saved.x0 <= box.x0 and box.x1 <= saved.x1, text.get_text()
    import matplotlib.pyplot as plt
    plt.close(fig)
