"""Small helpers on the state tuple: plain floats, as in dynamics/eom.py (numpy's call
overhead on 3- and 4-vectors costs more than the arithmetic)."""


def rows(s):
    """6-tuple (xx, yy, zz, xy, xz, yz) -> 3×3 rows."""
    return ((s[0], s[3], s[4]), (s[3], s[1], s[5]), (s[4], s[5], s[2]))


def unit(q):
    """A quaternion tuple scaled to unit norm."""
    n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) ** 0.5
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def axpy(y, a, k):
    """y + a k, elementwise."""
    return tuple(yi + a * ki for yi, ki in zip(y, k))
