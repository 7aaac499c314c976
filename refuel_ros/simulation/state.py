"""Small helpers on the state tuple: plain floats, as in dynamics/eom.py (numpy's call
overhead on 3- and 4-vectors costs more than the arithmetic), or (N,) arrays of runs alike:
sqrt, not ** 0.5, which is pow() on a float and sqrt on an array (they differ in the last
bit once in about a thousand)."""
from ..dynamics.generic import sqrt


def rows(s):
    """6-tuple (xx, yy, zz, xy, xz, yz) -> 3×3 rows."""
    return ((s[0], s[3], s[4]), (s[3], s[1], s[5]), (s[4], s[5], s[2]))


def unit(q):
    """A quaternion tuple scaled to unit norm."""
    n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def axpy(y, a, k):
    """y + a k, elementwise."""
    return tuple(yi + a * ki for yi, ki in zip(y, k))
