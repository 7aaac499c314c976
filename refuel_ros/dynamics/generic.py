"""Math that takes a float or an array of runs alike, so that a batch of runs evaluates the
single run's own formulas (simulation/batched.py) and there is no second copy of any of them.

A quantity is a float (one run) or an (N,) array (N runs); vectors stay tuples of three of
them, as in eom.py. Each function here is math's for a float, which keeps the single run at
the speed of plain floats, and numpy's for an array.

A run must round alike alone and in a batch (simulation/dop853.py), so generic code writes
x * x, sqrt(x) and 1 / x, never x ** 2, x ** 0.5 or x ** -1: on a float those are C's pow(),
on an array numpy's square, sqrt and reciprocal, and they differ in the last bit about once
in a thousand (measured: 182 of 200 000 values for 2 and 0.5, 144 for -1). Other powers
are pow() on both.

For the same reason the transcendental functions take the C library's value on an array
too, element by element: numpy's own sin, cos, exp, arcsin, arccos and arctan2 are SIMD
code on a CPU with AVX-512 and round differently from libm there (measured on this
project's 2-core AMD EPYC VM, numpy 2.4.6: the penumbra fraction of a shadow 1.4e-9 apart),
while elsewhere they call libm. Libm everywhere makes a run the same alone and in a batch on
every machine, at about 15 µs per call on 256 runs (bench/bench_batch.py has the cost).
"""
import math

import numpy as np

_SCALAR = (float, int)


def is_scalar(x):
    return isinstance(x, _SCALAR)


def _either(on_float, on_array):
    """One function of one argument: on_float for a float, on_array for an array."""
    def function(x):
        return on_float(x) if isinstance(x, _SCALAR) else on_array(x)
    function.__name__ = on_float.__name__
    return function


def _libm(on_float, on_array):
    """on_float (math's) on every element of an array, numpy's value (NaN, inf) where math
    refuses one (a branch np.where evaluates for runs that do not take it)."""
    def each(*arrays):
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
        shape = arrays[0].shape
        columns = [a.ravel().tolist() for a in arrays]
        try:
            values = np.fromiter(map(on_float, *columns), float, arrays[0].size)
        except (ValueError, OverflowError):
            with np.errstate(all='ignore'):
                values = np.array([_guarded(on_float, on_array, args) for args in zip(*columns)])
        return values.reshape(shape)
    return each


def _guarded(on_float, on_array, args):
    try:
        return on_float(*args)
    except (ValueError, OverflowError):
        return float(on_array(*args))


sqrt = _either(math.sqrt, np.sqrt)  # correctly rounded in IEEE 754: the same everywhere
exp = _either(math.exp, _libm(math.exp, np.exp))
sin = _either(math.sin, _libm(math.sin, np.sin))
cos = _either(math.cos, _libm(math.cos, np.cos))
asin = _either(math.asin, _libm(math.asin, np.arcsin))
acos = _either(math.acos, _libm(math.acos, np.arccos))
radians = _either(math.radians, np.radians)  # x * (pi / 180) on both
# x ** 0.5 as a float rounds it (C's pow()), on an array too: for eom.rk4_step, which has
# always written it so and whose runs keep their bits
pow_half = _either(lambda x: x ** 0.5, _libm(lambda x: math.pow(x, 0.5), np.sqrt))
_atan2 = _libm(math.atan2, np.arctan2)


def atan2(y, x):
    if isinstance(y, _SCALAR) and isinstance(x, _SCALAR):
        return math.atan2(y, x)
    return _atan2(y, x)


def all_finite(values):
    """Whether every float, or every element of every array, of values is finite."""
    return all(math.isfinite(v) if isinstance(v, _SCALAR) else bool(np.isfinite(v).all())
               for v in values)


def where(condition, a, b):
    """a where condition holds, else b (either may be a float or an array)."""
    if isinstance(condition, (bool, np.bool_)):
        return a if condition else b
    return np.where(condition, a, b)


def minimum(a, b):
    if isinstance(a, _SCALAR) and isinstance(b, _SCALAR):
        return a if a <= b else b
    return np.minimum(a, b)


def maximum(a, b):
    if isinstance(a, _SCALAR) and isinstance(b, _SCALAR):
        return a if a >= b else b
    return np.maximum(a, b)


def clip(x, low, high):
    return minimum(high, maximum(low, x))
