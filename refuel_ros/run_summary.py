"""What ``refuel simulate`` prints when a run ends: one line per quantity a user checks first
(time, transfer, ω, I, |H|, the line, slosh, wheels, panels, thrusters, flow stops)."""
import numpy as np

from .errors import fold


def summary(scenario, sim, tr, wall, run=None):
    """Human-readable closing lines of a run."""
    h = np.linalg.norm(tr.angular_momentum, axis=1)
    w0, w1 = tr.omega[0], tr.omega[-1]
    lines = [
        f'scenario      {scenario.name}: {fold(scenario.description, 160)}',
        f'simulated     {tr.t[-1] - tr.t[0]:.1f} s in {wall:.2f} s wall '
        f'({(tr.t[-1] - tr.t[0]) / max(wall, 1e-9):.0f} sim-s per wall-s)',
        f'transferred   {tr.transferred[-1]:.3f} kg '
        f'({scenario.transfer.source} -> {scenario.transfer.target})',
        f'omega start   {np.array2string(w0, precision=6)} rad/s (|w| {np.linalg.norm(w0):.6g})',
        f'omega end     {np.array2string(w1, precision=6)} rad/s (|w| {np.linalg.norm(w1):.6g})',
        f'I_yy          {tr.inertia[0, 1, 1]:.6g} -> {tr.inertia[-1, 1, 1]:.6g} kg m^2',
        f'|H| change    {np.max(np.abs(h / h[0] - 1.0)) if h[0] > 0 else 0.0:.2e} (relative, '
        + (f'external torques: {", ".join(scenario.environment.enabled())})'
           if scenario.environment.enabled() else 'torque-free: conserved up to round-off)'),
    ]
    peak = np.linalg.norm(tr.line_momentum, axis=1).max() if sim.line is not None else 0.0
    if sim.line is not None and (peak > 0.0 or sim.rcs is None):
        lines.append(f'line h_rel    peak {peak:.6g} N m s ' + (
            '(the line misses the COM: the propellant in it carries momentum, included in H)'
            if peak > 0.0 else '(nothing flowed)'))
    if sim.slosh is not None:
        n = sim.slosh.n
        lines.append(f'slosh         peak displacement {np.abs(tr.slosh[:, :n]).max():.3g} m, '
                     f'{n} axes; energy {tr.kinetic_energy[0] + tr.potential_energy[0]:.6g} -> '
                     f'{tr.kinetic_energy[-1] + tr.potential_energy[-1]:.6g} J')
    if sim.panels is not None:
        peak = np.abs(tr.panel_angle).max(axis=0)
        lines.append('panels        peak hinge angle ' + ', '.join(
            f'{name} {a:.3g} rad' for name, a in zip(sim.panel_names, peak))
            + f'; energy {tr.kinetic_energy[0] + tr.potential_energy[0]:.6g} -> '
            f'{tr.kinetic_energy[-1] + tr.potential_energy[-1]:.6g} J')
    for t, reason in sim.events:
        lines.append(f'flow stopped  at t = {t:.3f} s: {reason}')
    if not sim.events and sim.flow_stop_reason and not tr.flow_rate.any():
        lines.append(f'no flow       {sim.flow_stop_reason} from the start')
    for t, what in sim.rcs_events:
        lines.append(f'thrusters     at t = {t:.3f} s: {what}')
    for t, what in sim.shadow_events:
        lines.append(f'shadow        at t = {t:.3f} s: {what}')
    if sim.wheels is not None:
        peak = np.abs(tr.wheel_speed).max(axis=0)
        lines.append('wheels        peak speed ' + ', '.join(
            f'{n} {p:.4g}/{w.max_speed:g}'
            for n, p, w in zip(sim.wheel_names, peak, scenario.wheels)) + ' rad/s')
    if run is not None and run.readings:
        imu = sum(r.gyro is not None for r in run.readings)
        fixes = sum(r.attitude is not None for r in run.readings)
        outages = sum(r.outage for r in run.readings)
        lines.append(f'sensors       {imu} IMU readings, {fixes} star tracker fixes, '
                     f'{outages} Sun outages')
    if run is not None and run.effort is not None and run.controlled:
        values = run.effort.values(wheels=sim.wheels is not None, thrusters=sim.rcs is not None)
        text = {'torque_integral_nms': 'int |tau_c| dt {:.6g} N m s',
                'peak_wheel_momentum_nms': 'peak wheel momentum {:.6g} N m s',
                'wheel_energy_j': 'wheel energy {:.6g} J',
                'propellant_kg': 'thruster propellant {:.6g} kg', 'firings': '{} firings'}
        lines.append('control       ' + ', '.join(text[k].format(v) for k, v in values.items()))
    return '\n'.join(lines)
