"""Figures like the source study's: orientation and rates vs time, torques by source, mass
properties, flow; and differences between two runs (e.g. with and without transfer).

Figures are first built as data (``Figure`` of ``Panel`` of ``Series``), then drawn to PNG
with matplotlib's Agg backend, so tests can check the arrays that get plotted. Before drawing,
``tidy`` labels what a reader would otherwise misread: curves equal to round-off are drawn
once, labelled "a = b"; a panel whose values are round-off next to the figure's signal
(|y| <= ROUNDOFF x the largest panel) or a constant carrying round-off wiggles is marked so and
drawn at a scale that shows it flat, not magnified to full height.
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
    gaps: bool = False  # its NaN are gaps left on purpose (zeros off a log axis), not data


ROUNDOFF = 1e-9  # relative size under which values are taken as floating-point round-off


@dataclass
class Panel:
    ylabel: str
    series: list = field(default_factory=list)
    note: str = ''  # set by tidy(): 'round-off only ...' or 'constant ...'
    ylim: tuple = None
    yscale: str = 'linear'  # or 'log' (magnitudes of very different sizes)


@dataclass
class Figure:
    name: str  # file stem
    title: str
    panels: list
    scale: float = 0.0  # size of the signal round-off is judged against (0: the panels')
    xlabel: str = 'sim time (s)'


def euler_deg(arrays):
    """(t, roll/pitch/yaw in degrees wrapped to (-180, 180]) from refuel/euler_321, or None."""
    euler = find(arrays, 'refuel/euler_321')
    if euler is None:
        return None
    return euler.t, wrap_deg(np.degrees(euler.fields['vector']))


def wrap_deg(deg):
    """Angles in degrees wrapped to (-180, 180]."""
    return 180.0 - np.mod(180.0 - deg, 360.0)


def _euler_frame(arrays):
    euler = find(arrays, 'refuel/euler_321')
    return (euler.frame_id or 'lvlh') if euler is not None else 'lvlh'


def run_figures(arrays):
    """The figures of one run ({topic: TopicArrays} from load_log)."""
    figures = []
    angles = euler_deg(arrays)
    if angles is not None:
        t, deg = angles
        title = f'3-2-1 Euler angles of stack w.r.t. {_euler_frame(arrays)}'
        figures.append(Figure('orientation', title, [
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
    figures += _momentum_figures(arrays)
    return figures


def _momentum_figures(arrays):
    """Total angular momentum and energy (issue 10), the slosh masses, the reaction wheels and
    the hinged panels when there are."""
    out = []
    momentum, energy = find(arrays, 'refuel/angular_momentum'), find(arrays, 'refuel/energy')
    if momentum is not None and energy is not None:
        h = momentum.fields['vector']
        e = energy.fields['data']
        springs = ('kinetic + springs' if 'spring_potential_energy_j' in (energy.labels or ())
                   else 'kinetic + slosh springs')
        out.append(Figure('momentum_energy', 'Total angular momentum about the COM (eci) and '
                          'energy', [
                              Panel('H (N·m·s)', [Series(f'H{a}', momentum.t, h[:, i])
                                                  for i, a in enumerate('xyz')]),
                              Panel('|H| (N·m·s)', [Series('|H|', momentum.t,
                                                           np.linalg.norm(h, axis=1))]),
                              Panel('energy (J)', [Series(springs, energy.t, e[:, 0] + e[:, 2]),
                                                   Series('½ ωᵀIω', energy.t, e[:, 1])])]))
    slosh = find(arrays, 'refuel/slosh')
    if slosh is not None and slosh.labels:
        n = len(slosh.labels) // 2
        names = [label.rsplit('.', 1)[0] for label in slosh.labels[:n]]
        d = slosh.fields['data']
        out.append(Figure('slosh', 'Slosh masses, along their axes (stack)', [
            Panel('displacement (m)', [Series(name, slosh.t, d[:, i])
                                       for i, name in enumerate(names)]),
            Panel('rate (m/s)', [Series(name, slosh.t, d[:, n + i])
                                 for i, name in enumerate(names)])]))
    wheels = find(arrays, 'refuel/wheels')
    if wheels is not None and wheels.labels:
        out.append(Figure('wheels', 'Reaction wheels: speed relative to the body, motor torque', [
            Panel(title, [Series(name, wheels.t, wheels.fields[key][:, i])
                          for i, name in enumerate(wheels.labels)])
            for title, key in (('speed (rad/s)', 'velocity'), ('motor torque (N·m)', 'effort'))]))
    panels = find(arrays, 'refuel/panels')
    if panels is not None and panels.labels:
        out.append(Figure('panels', 'Hinged panels: angle about the hinge, rate, hinge torque', [
            Panel(title, [Series(name, panels.t, panels.fields[key][:, i])
                          for i, name in enumerate(panels.labels)])
            for title, key in (('angle (rad)', 'position'), ('rate (rad/s)', 'velocity'),
                               ('spring and damper torque (N·m)', 'effort'))]))
    return out


def momentum(arrays):
    """(t, H (N, 3) N·m·s in eci) from refuel/angular_momentum, or None (older logs)."""
    h = find(arrays, 'refuel/angular_momentum')
    return None if h is None else (h.t, h.fields['vector'])


def overlap(a, b):
    """(start, end) s of sim time both runs cover (by refuel/angular_velocity), or None."""
    ra, rb = rates(a), rates(b)
    if ra is None or rb is None:
        return None
    start, end = max(ra[0][0], rb[0][0]), min(ra[0][-1], rb[0][-1])
    return (start, end) if end >= start else None


COMPARED = (('orientation', 'Euler angles', 'refuel/euler_321', 'deg', ('roll', 'pitch', 'yaw')),
            ('angular_velocity', 'Angular velocity', 'refuel/angular_velocity', 'rad/s',
             ('ωx', 'ωy', 'ωz')),
            ('angular_momentum', 'Total angular momentum (eci)', 'refuel/angular_momentum',
             'N·m·s', ('Hx', 'Hy', 'Hz')))


@dataclass
class Difference:
    """Run b minus run a for one quantity, on a's time base (b interpolated), over the sim
    time both cover."""
    name: str
    title: str
    topic: str
    unit: str
    axes: tuple
    ta: np.ndarray
    ya: np.ndarray
    tb: np.ndarray
    yb: np.ndarray
    diff: np.ndarray  # (len(ta), 3)

    def largest(self):
        """(axis, |B − A|, t) of the largest difference."""
        k = np.unravel_index(np.argmax(np.abs(self.diff)), self.diff.shape)
        return self.axes[k[1]], float(abs(self.diff[k])), float(self.ta[k[0]])


def differences(a, b):
    """[Difference] of every quantity both runs hold, over the sim time both cover only:
    holding one run's last value past its end would be a difference no run had."""
    window = overlap(a, b)
    getters = {'orientation': euler_deg, 'angular_velocity': rates, 'angular_momentum': momentum}
    out = []
    for name, title, topic, unit, axes in COMPARED if window else ():
        ta_ya, tb_yb = getters[name](a), getters[name](b)
        if ta_ya is None or tb_yb is None:
            continue
        (ta, ya), (tb, yb) = _within(*ta_ya, window), _within(*tb_yb, window)
        if len(ta) == 0 or len(tb) == 0:
            continue
        if unit == 'deg':  # the difference of two angles, wrapped: 179° − (−179°) is −2°
            diff = wrap_deg(np.column_stack([np.interp(ta, tb, np.unwrap(yb[:, i], period=360))
                                             for i in range(3)]) - ya)
        else:
            diff = np.column_stack([np.interp(ta, tb, yb[:, i]) for i in range(3)]) - ya
        out.append(Difference(name, title, topic, unit, axes, ta, ya, tb, yb, diff))
    return out


def compare_figures(a, b, label_a='A', label_b='B'):
    """Figures of run b minus run a (differences()), plus both overlaid."""
    window = overlap(a, b)
    figures = []
    for d in differences(a, b):
        span = f'(both cover t = {window[0]:g} to {window[1]:g} s)'
        figures.append(Figure(f'compare_{d.name}', f'{d.title}: {label_b} − {label_a} {span}', [
            Panel(f'Δ{n} ({d.unit})', [Series(f'{label_b} − {label_a}', d.ta, d.diff[:, i])])
            for i, n in enumerate(d.axes)], scale=float(np.max(np.abs(d.ya), initial=0.0))))
        figures.append(Figure(f'overlay_{d.name}', f'{d.title}: {label_a} and {label_b} {span}', [
            Panel(f'{n} ({d.unit})', [Series(label_a, d.ta, d.ya[:, i]),
                                      Series(label_b, d.tb, d.yb[:, i])])
            for i, n in enumerate(d.axes)]))
    return figures


def _within(t, y, window):
    keep = (t >= window[0]) & (t <= window[1])
    return t[keep], y[keep]


DRAW_MAX = 1e150  # |y| beyond this is not drawn: an axis of ±1.7e308 overflows matplotlib


def tidy(figure):
    """Leave out what cannot be drawn, merge equal curves and mark round-off and constant
    panels (see the module doc)."""
    hidden = [_mask(panel) for panel in figure.panels]
    peaks = [_peak(panel) for panel in figure.panels]
    reference = figure.scale or max(peaks, default=0.0)
    for panel, peak, left_out in zip(figure.panels, peaks, hidden):
        panel.series = _merge_equal(panel.series)
        values = np.concatenate([s.y for s in panel.series])
        values = values[np.isfinite(values)]
        if reference == 0.0 or peak <= ROUNDOFF * reference or not values.size:
            panel.note = 'round-off only' if peak else 'zero'
            panel.ylim = (-max(reference, 1e-300), max(reference, 1e-300))
        else:
            mid = 0.5 * (values.max() + values.min())
            if values.max() - values.min() <= ROUNDOFF * abs(mid):
                panel.note = f'constant {mid:.9g} (to round-off)'
                panel.ylim = (mid - 1e-3 * abs(mid), mid + 1e-3 * abs(mid))
        if left_out:
            panel.note = (f'{left_out} values non-finite or beyond ±{DRAW_MAX:g}, not drawn'
                          + (f'; {panel.note}' if panel.note else ''))
    return figure


def _mask(panel):
    """Replace non-finite and off-scale values by NaN (a gap in the curve); their count."""
    hidden = 0
    for s in panel.series:
        bad = ~(np.abs(s.y) <= DRAW_MAX)  # NaN compares false: bad too
        if bad.any():
            hidden += int((bad & ~np.isnan(s.y)).sum() if s.gaps else bad.sum())
            s.y = np.where(bad, np.nan, s.y)
    return hidden


def _peak(panel):
    finite = [np.max(np.abs(s.y[np.isfinite(s.y)])) for s in panel.series
              if np.any(np.isfinite(s.y))]
    return max(finite, default=0.0)


def _merge_equal(series):
    """Series equal to round-off (same times) drawn once, labelled 'a = b'."""
    merged = []
    for s in series:
        for i, m in enumerate(merged):
            scale = max(np.max(np.abs(m.y), initial=0.0), np.max(np.abs(s.y), initial=0.0))
            if m.t.shape == s.t.shape and np.array_equal(m.t, s.t) and \
                    np.max(np.abs(m.y - s.y), initial=0.0) <= ROUNDOFF * scale:
                merged[i] = Series(f'{m.label} = {s.label}', m.t, m.y)
                break
        else:
            merged.append(s)
    return merged


def rates(arrays):
    """(t, ω (N, 3)) from refuel/angular_velocity, or None."""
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
        fig = draw(fig_data)
        path = out_dir / f'{fig_data.name}.png'
        # 'tight': the saved area grows to hold every label (a long tick label clipped ωz's)
        fig.savefig(path, dpi=100, bbox_inches='tight', pad_inches=0.1)
        plt.close(fig)
        paths.append(path)
    return paths


def draw(fig_data):
    """The matplotlib figure of a Figure (tidied first)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    tidy(fig_data)
    fig, axes = plt.subplots(len(fig_data.panels), 1, sharex=True, squeeze=False,
                             figsize=(9.5, 2.2 * len(fig_data.panels) + 0.8))
    for ax, panel in zip(axes[:, 0], fig_data.panels):
        for s in panel.series:
            ax.plot(s.t, s.y, label=s.label, linewidth=1.0)
        ax.set_ylabel(panel.ylabel)
        ax.set_yscale(panel.yscale)
        ax.grid(True, alpha=0.3)
        if panel.ylim is not None:
            ax.set_ylim(*panel.ylim)
        if panel.yscale == 'linear':  # 0.0100041, not "1e-6+1e-2" above the axis
            ax.ticklabel_format(axis='y', useOffset=False)
        if panel.note:
            ax.text(0.01, 0.92, panel.note, transform=ax.transAxes, fontsize='small',
                    va='top', bbox={'facecolor': 'white', 'alpha': 0.8, 'pad': 2})
        if len(panel.series) > 1 or '=' in panel.series[0].label:
            # outside the axes, right: a legend never covers a curve
            ax.legend(fontsize='small', loc='upper left', bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel(fig_data.xlabel)
    fig.suptitle(fig_data.title)
    fig.tight_layout()
    return fig
