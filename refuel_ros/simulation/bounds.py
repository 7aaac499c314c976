"""When a state is no spacecraft's: the run stops with a SimulationError at the last good
state rather than integrate into overflow (or, adaptively, shrink its step for ever)."""
import math

from ..environment.orbit import R_EARTH
from ..errors import InputError, SimulationError

OMEGA_LIMIT = 1e3  # rad/s, any axis (about 10 000 rpm)
ORBIT_RADIUS_MAX = 1e9  # m (the Moon is at 3.8e8)
SLOSH_LIMIT = 1e3  # m/s: a slosh rate for set_state beyond any tank's (the reach is per tank)
ARITHMETIC = (ZeroDivisionError, OverflowError, ValueError)  # from math on absurd values


def finite_vector(value, what, size=3):
    """value as a tuple of size finite floats, or InputError naming what."""
    try:
        v = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise InputError(f'{what}: expected {size} numbers, got {value!r}') from None
    if len(v) != size or not all(math.isfinite(c) for c in v):
        raise InputError(f'{what}: expected {size} finite numbers, got {value!r}')
    return v


def out_of_bounds(sim, state):
    """Why state is no spacecraft's (non-finite, spinning past OMEGA_LIMIT, orbit in the
    ground or past ORBIT_RADIUS_MAX, a part's states out of its model), or None. A few adds
    per step."""
    total = sum(state)
    if total - total != 0.0:  # NaN or inf somewhere (inf - inf is NaN)
        names = ['q_w', 'q_x', 'q_y', 'q_z', 'omega_x', 'omega_y', 'omega_z', 'transferred']
        names += ['r_x', 'r_y', 'r_z', 'v_x', 'v_y', 'v_z'][:sim._orbit_size]
        names += sim._coupling.labels()
        bad = [n for n, v in zip(names, state) if not math.isfinite(v)]
        return f'{", ".join(bad[:3])} not finite'
    w = max(abs(state[4]), abs(state[5]), abs(state[6]))
    if w > OMEGA_LIMIT:
        return f'angular rate {w:.3g} rad/s beyond {OMEGA_LIMIT:g} rad/s'
    if sim._orbit_size:
        r = math.sqrt(state[8] ** 2 + state[9] ** 2 + state[10] ** 2)
        if r < R_EARTH:
            return f'the orbit reached the ground (|r| = {r / 1e3:.1f} km)'
        if r > ORBIT_RADIUS_MAX:
            return f'the orbit left for deep space (|r| = {r:.3g} m)'
    return sim._coupling.problem(state[sim._eff:])


def stop(problem, t):
    raise SimulationError(
        f'the run stops after t = {t:.6g} s: {problem}. The scenario or the inputs are '
        'beyond what a spacecraft does (check masses against sizes, thrust, drag); '
        'nothing past this point is written')
