"""Jumps over an instant: a step of ṁ (the flow commanded, stopped at a limit) or of the
parts' momentum (a thruster switching) is applied as the impulse that keeps the whole
momentum R (I_C ω + Σ h) continuous; the attitude and the positions do not move."""
from ..dynamics.vec import add
from . import rhs


def kick(sim, dh):
    """Apply a step dh (N·m·s, stack axes) of the effectors' momentum over an instant:
    Δω = −(I_C − Σ G B⁻¹ R)⁻¹ dh, and the effectors' own jumps (effectors.Coupling)."""
    if any(dh):
        def solve(inst, terms):
            return sim._coupling.kick(inst, terms, dh)
        impulse(sim, sim.flow_rate, solve)


def impulse(sim, mdot, solve):
    """Apply the jumps solve(inst, terms) -> (Δω, [Δ effector rates]) of an impulse, with
    the effectors' terms at flow mdot; the attitude and the positions do not move."""
    s = sim._state
    y = s[sim._eff:]
    inst = rhs.instant(sim, s, mdot, 0.0)
    sim._coupling.adjust(inst, y)
    d_omega, jumps = solve(inst, sim._coupling.terms(inst, y))
    sim._state = s[:4] + add(s[4:7], d_omega) + s[7:sim._eff] \
        + sim._coupling.jumped(y, jumps)


def jump(sim, change):
    """Apply a step of change kg/s in ṁ as the impulse that keeps R(I_C ω + Σh) continuous
    (effectors.Coupling.impulse); the attitude and the slosh positions do not move."""
    if change != 0.0 and not sim._fast:
        impulse(sim, 0.0, lambda inst, terms: sim._coupling.impulse(inst, terms, change))
