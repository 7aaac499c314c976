"""Figures like the source study's: orientation and rates vs time, torques by source, mass
properties, flow; and differences between two runs (e.g. with and without transfer).

Figures are first built as data (``Figure`` of ``Panel`` of ``Series``), then drawn to PNG
with matplotlib's Agg backend, so tests can check the arrays that get plotted.
"""
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .arrays import find


@dataclass
class Series:
    label: str
    t: np.ndarray
    y: np.ndarray


@dataclass
class Panel:
    ylabel: str
    series: list = field(default_factory=list)


@dataclass
class Figure:
    name: str  # file stem
    title: str
    panels: list


def euler_deg(arrays):
    """(t, roll/pitch/yaw in degrees, unwrapped) from refuel/euler_321, or None."""
    euler = find(arrays, 'refuel/euler_321')
    if euler is None:
        return None
    return euler.t, np.degrees(np.unwrap(euler.fields['vector'], axis=0))


def run_figures(arrays):
    """The figures of one run ({topic: TopicArrays} from load_log)."""
    figures = []
    angles = euler_deg(arrays)
    if angles is not None:
        t, deg = angles
        figures.append(Figure('orientation', 'Orientation (3-2-1 Euler angles)', [
            Panel(f'{name} (deg)', [Series(name, t, deg[:, i])])
            for i, name in enumerate(('roll', 'pitch', 'yaw'))]))
    rate = find(arrays, 'refuel/angular_velocity')
    if rate is not None:
        w = rate.fields['vector']
        figures.append(Figure('angular_velocity', 'Angular velocity, stack axes', [
            Panel(f'ω{axis} (rad/s)', [Series(f'ω{axis}', rate.t, w[:, i])])
            for i, axis in enumerate('xyz')] + [
            Panel('|ω| (rad/s)', [Series('|ω|', rate.t, np.linalg.norm(w, axis=1))])]))
    torques = sorted((t, a) for t, a in arrays.items() if 'refuel/torque/' in t)
    if torques:
        figures.append(Figure('torques', 'Torques about the COM, by source (stack axes)', [
            Panel(f'τ{axis} (N·m)', [Series(t.rsplit('/', 1)[-1], a.t, a.fields['torque'][:, i])
                                     for t, a in torques]) for i, axis in enumerate('xyz')]))
    mass = find(arrays, 'refuel/mass_properties')
    if mass is not None:
        inertia = mass.fields['inertia']
        figures.append(Figure('mass_properties', 'Mass properties', [
            Panel('COM x (m)', [Series('com x', mass.t, mass.fields['com'][:, 0])]),
            Panel('inertia (kg·m²)', [Series(n, mass.t, inertia[:, i, i])
                                      for i, n in enumerate(('Ixx', 'Iyy', 'Izz'))]),
            Panel('mass (kg)', [Series('total', mass.t, mass.fields['mass'])])]))
    transfer = find(arrays, 'refuel/transfer')
    if transfer is not None:
        data = transfer.fields['data']
        figures.append(Figure('transfer', 'Propellant transfer', [
            Panel('fuel (kg)', [Series('donor', transfer.t, data[:, 0]),
                                Series('receiver', transfer.t, data[:, 1])]),
            Panel('flow rate (kg/s)', [Series('applied', transfer.t, data[:, 2])])]))
    return figures


def compare_figures(a, b, label_a='A', label_b='B'):
    """Figures of run b minus run a on a's time base (b interpolated), plus both overlaid."""
    figures = []
    for name, title, get, unit in (
            ('orientation', 'Euler angles', euler_deg, 'deg'),
            ('angular_velocity', 'Angular velocity', _rates, 'rad/s')):
        ta_ya, tb_yb = get(a), get(b)
        if ta_ya is None or tb_yb is None:
            continue
        (ta, ya), (tb, yb) = ta_ya, tb_yb
        yb_on_a = np.column_stack([np.interp(ta, tb, yb[:, i]) for i in range(yb.shape[1])])
        names = ('roll', 'pitch', 'yaw') if unit == 'deg' else ('ωx', 'ωy', 'ωz')
        figures.append(Figure(f'compare_{name}', f'{title}: {label_b} − {label_a}', [
            Panel(f'Δ{n} ({unit})',
                  [Series(f'{label_b} − {label_a}', ta, yb_on_a[:, i] - ya[:, i])])
            for i, n in enumerate(names)]))
        figures.append(Figure(f'overlay_{name}', f'{title}: {label_a} and {label_b}', [
            Panel(f'{n} ({unit})', [Series(label_a, ta, ya[:, i]), Series(label_b, tb, yb[:, i])])
            for i, n in enumerate(names)]))
    return figures


def _rates(arrays):
    rate = find(arrays, 'refuel/angular_velocity')
    return None if rate is None else (rate.t, rate.fields['vector'])


def render(figures, out_dir):
    """Draw each Figure to out_dir/<name>.png; returns the paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for fig_data in figures:
        fig, axes = plt.subplots(len(fig_data.panels), 1, sharex=True, squeeze=False,
                                 figsize=(8, 2.2 * len(fig_data.panels) + 0.8))
        for ax, panel in zip(axes[:, 0], fig_data.panels):
            for s in panel.series:
                ax.plot(s.t, s.y, label=s.label, linewidth=1.0)
            ax.set_ylabel(panel.ylabel)
            ax.grid(True, alpha=0.3)
            if len(panel.series) > 1:
                ax.legend(fontsize='small', loc='best')
        axes[-1, 0].set_xlabel('sim time (s)')
        fig.suptitle(fig_data.title)
        fig.tight_layout()
        path = out_dir / f'{fig_data.name}.png'
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
