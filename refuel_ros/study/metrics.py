"""The numbers of one sweep row, from a run's Trajectory (and its baseline's, and the control
effort when a controller was in the loop). Frames: ω and the torques in stack axes, I_C about
the COM in stack axes.

* omega_ratio_x/y/z     ω_i(T) / ω_i(0) (empty when ω_i(0) = 0)
* inertia_ratio_xx/...  I_ii(0) / I_ii(T): the torque-free expectation of ω_i(T)/ω_i(0) for a
                        spin about a principal axis (d(I_ii ω_i)/dt = 0, PHYSICS.md §1.9)
* torque_<source>_peak  max over the samples of |τ| (N·m); _rms: sqrt(∫|τ|² dt / T)
* attitude_dev_*        the rotation angle between the run's attitude and its baseline's (the
                        same run with no flow) at the same sample times: largest and at the
                        end (rad), and the first time it exceeds 1° (s; empty if never: a
                        spinning stack's phase drifts until the largest is π);
                        rate_dev_max max |ω − ω_baseline| (rad/s)
* effort_*              control.effort.Effort.values (and baseline_effort_*)
"""
import math

import numpy as np

AXES = 'xyz'
ONE_DEGREE = math.radians(1.0)


def row(tr, baseline=None, effort=None, baseline_effort=None):
    """{column: number} of a run; NaN where a ratio has no meaning."""
    t = tr.t
    out = {'duration_s': float(t[-1] - t[0]), 'transferred_kg': float(tr.transferred[-1])}
    w0, w1 = tr.omega[0], tr.omega[-1]
    for k, axis in enumerate(AXES):
        out[f'omega_ratio_{axis}'] = float(w1[k] / w0[k]) if w0[k] != 0.0 else float('nan')
    for k, axis in enumerate(AXES):
        out[f'inertia_ratio_{axis}{axis}'] = float(tr.inertia[0, k, k] / tr.inertia[-1, k, k])
    for source, torque in tr.torques.items():
        magnitude = np.linalg.norm(torque, axis=1)
        out[f'torque_{source}_peak_nm'] = float(magnitude.max())
        out[f'torque_{source}_rms_nm'] = rms(t, magnitude)
    if baseline is not None:
        angle = attitude_angle(tr.quaternion, baseline.quaternion)
        out['attitude_dev_max_rad'] = float(angle.max())
        out['attitude_dev_end_rad'] = float(angle[-1])
        apart = np.flatnonzero(angle > ONE_DEGREE)
        out['attitude_dev_1deg_s'] = float(t[apart[0]] - t[0]) if len(apart) else math.nan
        out['rate_dev_max_rad_s'] = float(np.linalg.norm(tr.omega - baseline.omega,
                                                         axis=1).max())
    for prefix, values in (('effort_', effort), ('baseline_effort_', baseline_effort)):
        for name, value in (values or {}).items():
            out[prefix + name] = float(value)
    return out


def attitude_angle(qa, qb):
    """Rotation angle (rad) of qb* ⊗ qa for (N, 4) scalar-first quaternions, accurate for
    small angles too (atan2 of the vector part over the scalar part)."""
    wa, va = qa[:, 0], qa[:, 1:]
    wb, vb = qb[:, 0], qb[:, 1:]
    scalar = wb * wa + np.sum(vb * va, axis=1)
    vector = wb[:, None] * va - wa[:, None] * vb - np.cross(vb, va)
    return 2.0 * np.arctan2(np.linalg.norm(vector, axis=1), np.abs(scalar))


def rms(t, values):
    """sqrt(∫ v² dt / T) by the trapezoid rule (the value itself for a single sample)."""
    span = t[-1] - t[0]
    if span <= 0.0:
        return float(values[0])
    return float(np.sqrt(np.trapezoid(values * values, t) / span))
