"""Logs to arrays, figures, comparisons and CSV: the data plotted is the data logged."""
import csv

import numpy as np
import pytest

from refuel_ros.analysis.arrays import find, load_log, to_dataframe
from refuel_ros.analysis.export import export_csv
from refuel_ros.analysis.plots import compare_figures, render, run_figures, wrap_deg
from refuel_ros.cli import main
from refuel_ros.simulation import Simulator
from refuel_ros.log import write_trajectory

from helpers import mission


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """The OE case with and without transfer, 300 s, environment on."""
    base = tmp_path_factory.mktemp('runs')
    out = {}
    for name, rate in (('transfer', 0.05), ('still', 0.0)):
        sc = mission('oe_astro_nextsat', gravity_gradient=True, drag={'cd': 2.2})
        sim = Simulator(sc)
        sim.set_flow_rate(rate)
        tr = sim.advance(300.0, 1.0)
        write_trajectory(base / name, tr, sc)
        out[name] = (base / name, tr)
    return out


def test_load_log_gives_the_simulated_arrays(runs):
    path, tr = runs['transfer']
    arrays = load_log(path)
    np.testing.assert_array_equal(find(arrays, 'refuel/angular_velocity').fields['vector'],
                                  tr.omega)
    np.testing.assert_array_equal(find(arrays, 'refuel/attitude').fields['quaternion'],
                                  tr.quaternion)
    np.testing.assert_array_equal(find(arrays, 'refuel/mass_properties').fields['inertia'],
                                  tr.inertia)
    np.testing.assert_array_equal(find(arrays, 'refuel/torque/drag').fields['torque'],
                                  tr.torques['drag'])
    np.testing.assert_allclose(find(arrays, 'refuel/attitude').t, tr.t, rtol=0, atol=1e-9)
    transfer = find(arrays, 'refuel/transfer')
    assert transfer.labels[0] == 'donor_fuel_kg'
    np.testing.assert_array_equal(transfer.fields['data'][:, 3], tr.transferred)


def test_run_figures_plot_the_logged_data_and_render_png(runs, tmp_path):
    path, tr = runs['transfer']
    figures = {f.name: f for f in run_figures(load_log(path))}
    assert set(figures) == {'orientation', 'angular_velocity', 'torques', 'mass_properties',
                            'transfer', 'momentum_energy'}  # 'slosh' only with slosh
    roll = figures['orientation'].panels[0].series[0]
    np.testing.assert_allclose(roll.y, wrap_deg(np.degrees(tr.euler_321[:, 0])), rtol=1e-12)
    sources = {s.label for s in figures['torques'].panels[1].series}
    assert sources == {'control', 'drag', 'gravity_gradient', 'mass_flow', 'total'}
    i_yy = figures['mass_properties'].panels[1].series[1]
    np.testing.assert_array_equal(i_yy.y, tr.inertia[:, 1, 1])
    paths = render(list(figures.values()), tmp_path)
    for p in paths:
        assert p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and p.stat().st_size > 5000


def test_compare_plots_the_difference_with_and_without_transfer(runs, tmp_path):
    (path_a, tr_a), (path_b, tr_b) = runs['still'], runs['transfer']
    figures = {f.name: f for f in compare_figures(load_log(path_a), load_log(path_b))}
    dwy = figures['compare_angular_velocity'].panels[1].series[0].y
    np.testing.assert_allclose(dwy, tr_b.omega[:, 1] - tr_a.omega[:, 1], rtol=0, atol=1e-15)
    assert np.abs(dwy).max() > 0.0  # the transfer changes the response
    dh = figures['compare_angular_momentum'].panels[0].series[0].y
    np.testing.assert_allclose(dh, tr_b.angular_momentum[:, 0] - tr_a.angular_momentum[:, 0],
                               rtol=0, atol=1e-12)
    assert main(['compare', str(path_a), str(path_b), '--out', str(tmp_path / 'c')]) == 0
    assert (tmp_path / 'c' / 'compare_orientation.png').stat().st_size > 5000


def test_compare_prints_the_largest_difference_of_each_topic_and_draws_only_when_asked(
        runs, tmp_path, capsys, monkeypatch):
    """Issue 25: compare printed file paths, no numbers, and wrote ./compare unasked.
    Oracle: the trajectories' own ω and H, differenced here."""
    (path_a, tr_a), (path_b, tr_b) = runs['still'], runs['transfer']
    monkeypatch.chdir(tmp_path)
    assert main(['compare', str(path_a), str(path_b)]) == 0
    assert list(tmp_path.iterdir()) == []  # nothing written
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()
            if line.startswith('refuel/')}
    dw = np.abs(tr_b.omega - tr_a.omega)
    assert float(rows['refuel/angular_velocity'][2]) == pytest.approx(dw.max(), rel=1e-3)
    assert rows['refuel/angular_velocity'][4] == ('ωx', 'ωy', 'ωz')[np.argmax(dw.max(axis=0))]
    dh = np.abs(tr_b.angular_momentum - tr_a.angular_momentum).max()
    assert float(rows['refuel/angular_momentum'][2]) == pytest.approx(dh, rel=1e-3)
    assert set(rows) == {'refuel/euler_321', 'refuel/angular_velocity', 'refuel/angular_momentum'}
    assert main(['compare', str(path_a), str(path_a)]) == 0  # a log against itself
    assert all(float(line.split()[2]) == 0.0 for line in capsys.readouterr().out.splitlines()
               if line.startswith('refuel/'))


def test_export_csv_has_one_file_per_topic_with_the_values(runs, tmp_path):
    path, tr = runs['transfer']
    paths = export_csv(load_log(path), tmp_path)
    rates = next(p for p in paths if p.name == 'refuel__angular_velocity.csv')
    with open(rates) as f:
        rows = list(csv.reader(f))
    assert rows[0] == ['t_s', 'vector_0', 'vector_1', 'vector_2']
    assert float(rows[1 + 100][2]) == tr.omega[100, 1]
    transfer = next(p for p in paths if p.name == 'refuel__transfer.csv')
    assert open(transfer).readline().strip() == \
        't_s,donor_fuel_kg,receiver_fuel_kg,flow_rate_kg_s,transferred_kg'


def test_plot_command_writes_pngs_next_to_the_log(runs, capsys):
    path, _ = runs['transfer']
    assert main(['plot', str(path)]) == 0
    assert (path / 'plots' / 'torques.png').is_file()


def test_dataframe_has_a_column_per_component(runs):
    pd = pytest.importorskip('pandas')
    path, tr = runs['transfer']
    frame = to_dataframe(find(load_log(path), 'refuel/transfer'))
    assert isinstance(frame, pd.DataFrame)
    np.testing.assert_array_equal(frame['transferred_kg'].to_numpy(), tr.transferred)
