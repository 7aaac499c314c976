"""The propellant flowing through the transfer line: a state part with no states of its own
(its momentum follows from ṁ and the line's shape; docs/physics.md, the transfer line)."""
from .parts import StatePart, Terms
from .vec import ZERO, add as _add, cross, scale as _scale, sub as _sub


def line_moment(waypoints):
    """(∫ r × dr, r_end − r_start) of a polyline (m², m): for a segment a -> b, r × dr is
    a × b ds, so the integral is Σ a_i × a_{i+1} exactly."""
    p = [tuple(float(c) for c in w) for w in waypoints]
    area = ZERO
    for a, b in zip(p, p[1:]):
        area = _add(area, cross(a, b))
    return area, _sub(p[-1], p[0])


class TransferLine(StatePart):
    """Propellant flowing through the line from donor to receiver (no states).

    h = ṁ ∫_line (r − c) × dr = ṁ (A − c × ΔP): steady incompressible flow, independent of the
    pipe's area and density (PHYSICS.md §1.7). ḣ = m̈ (A − c × ΔP) − ṁ ċ × ΔP.
    """

    name = 'line'

    def __init__(self, waypoints):
        self.area, self.span = line_moment(waypoints)

    def lever(self, com):
        """∫ (r − c) × dr (m²) for COM c."""
        return _sub(self.area, cross(com, self.span))

    def momentum(self, inst, y):
        """h (N·m·s, stack axes) alone, for outputs."""
        return _scale(inst.mdot, self.lever(inst.com))

    def terms(self, inst, y):
        lever = self.lever(inst.com)
        return Terms(h=_scale(inst.mdot, lever),
                     hdot0=_scale(-inst.mdot, cross(inst.com_rate, self.span)), hdot_m=lever)

    def derivative(self, y, accelerations):
        return ()

    def outputs(self, inst, y):
        return {'line_momentum': self.momentum(inst, y)}
