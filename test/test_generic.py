"""dynamics/generic.py: a float and an array of runs round alike, on any CPU.

Oracle: Python's math module on each element (the C library, what a single run uses). numpy's
own exp, arcsin and arccos differ from it in the last bit on AVX-512 machines (about 5 to 9 %
of values on this project's VM), so an array must not be handed to them."""
import math

import numpy as np
import pytest
from refuel_ros.dynamics import generic

VALUES = np.random.default_rng(7).uniform(-20.0, 20.0, 20000)
ONE_ARGUMENT = ((generic.exp, math.exp, 1.0), (generic.sin, math.sin, 1.0),
                (generic.cos, math.cos, 1.0), (generic.asin, math.asin, 20.0),
                (generic.acos, math.acos, 20.0), (generic.sqrt, math.sqrt, None),
                (generic.radians, math.radians, 1.0))


@pytest.mark.parametrize('function, libm, scale', ONE_ARGUMENT,
                         ids=[f[1].__name__ for f in ONE_ARGUMENT])
def test_an_array_is_each_float_bit_for_bit(function, libm, scale):
    x = np.abs(VALUES) if scale is None else VALUES / scale
    got = function(x)
    assert isinstance(got, np.ndarray) and got.shape == x.shape
    assert np.array_equal(got, [libm(v) for v in x.tolist()])
    assert function(float(x[3])) == libm(float(x[3]))


def test_atan2_of_arrays_and_of_an_array_with_a_float():
    y, x = VALUES, VALUES[::-1].copy()
    assert np.array_equal(generic.atan2(y, x), [math.atan2(a, b) for a, b in zip(y, x)])
    assert np.array_equal(generic.atan2(y, 2.0), [math.atan2(a, 2.0) for a in y])


def test_a_facet_table_keeps_its_shape():
    x = VALUES[:12].reshape(3, 4) / 20.0
    assert np.array_equal(generic.acos(x), np.vectorize(math.acos)(x))


def test_a_value_math_refuses_is_numpys_nan_or_inf_not_an_exception():
    """np.where evaluates both branches for every run: a value outside a function's domain
    in a run that does not take that branch must not stop the batch."""
    with np.errstate(all='ignore'):
        got = generic.acos(np.array([0.5, 1.5, -1.0]))
        big = generic.exp(np.array([1.0, 1000.0]))
    assert got[0] == math.acos(0.5) and math.isnan(got[1]) and got[2] == math.pi
    assert big[0] == math.e and big[1] == math.inf
