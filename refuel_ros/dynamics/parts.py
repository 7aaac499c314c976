"""The interface of the stack's state parts ("state effectors", as Basilisk calls them).

The *hub* is the thesis's rigid stack: structure, line mass and tank propellant at the tank
centroids, with propellant moved between tanks at the flow ṁ. An *effector* holds momentum
relative to the hub's structure: the propellant flowing through the line, slosh masses, (issue
11) reaction wheels. About the system COM C, in stack axes,

    H = I_C ω + Σ_e h_e

and the motion obeys dH/dt|_eci = τ_ext (a closed system), i.e. in stack axes

    I_C ω̇ + Σ_e G_e a_e = τ − İ_C ω − ω × H − Σ_e (ḣ⁰_e + m̈ ∂ḣ_e/∂m̈)       rotational rows
    R_e ω̇ + B_e a_e     = f⁰_e + m̈ ∂f_e/∂m̈                                 each effector's rows

a_e are the effector's accelerations (none for the line) and ḣ_e = ḣ⁰_e + G_e a_e + m̈ ∂ḣ_e/∂m̈.
Effectors couple only through the hub, so each one eliminates its own rows (a = B⁻¹ (f − R ω̇),
Basilisk's back-substitution): the hub solves a 3×3 system for ω̇, then every effector gets
its a_e. A step Δṁ of the flow is the same system integrated over an instant: the jump
[Δω, Δ rates] solves it against Δṁ times the m̈ columns (``Coupling.impulse``), which keeps
R (I_C ω + Σ h_e) continuous. Derivation and assumptions: docs/physics.md.

Every part is a ``StatePart`` (below): the equations' methods (``adjust``, ``terms``,
``derivative``, ``jumped``) and what the hub asks of any part for everything else (its loads,
energy, outputs, bounds, the propellant it takes out of the stack). The parts themselves live
one per module: the line (dynamics/line.py), slosh (dynamics/slosh.py), reaction wheels
(actuators/wheels.py), RCS thrusters (actuators/thrusters.py). ``Coupling`` joins whatever
list of parts a stack has, and the integrators and the sampler (simulation/) ask only the
Coupling: neither knows a part by name.
"""
from dataclasses import dataclass

from .eom import inverse6
from .vec import ZERO, add as _add, scale as _scale, sub as _sub

# Plain floats and tuples throughout, as in eom.py: on 3-vectors numpy's call overhead costs
# more than the arithmetic (np.cross alone took 90 µs), and this runs four times per RK4 step.
# Symmetric tensors are 6-tuples (xx, yy, zz, xy, xz, yz).


def sym_times(s, v):
    """6-tuple symmetric tensor times a vector."""
    return (s[0] * v[0] + s[3] * v[1] + s[4] * v[2], s[3] * v[0] + s[1] * v[1] + s[5] * v[2],
            s[4] * v[0] + s[5] * v[1] + s[2] * v[2])


def _lin6(*pairs):
    """Σ k_i T_i for (k_i, 6-tuple T_i) pairs."""
    a = b = c = d = e = f = 0.0
    for k, t in pairs:
        a += k * t[0]
        b += k * t[1]
        c += k * t[2]
        d += k * t[3]
        e += k * t[4]
        f += k * t[5]
    return (a, b, c, d, e, f)


@dataclass(slots=True)
class Instant:
    """The hub at one instant, stack axes: x (kg moved), ṁ, m̈ (kg/s, kg/s²), ω (rad/s),
    total mass M (kg), COM c (m) and its rate ċ (m/s), the known part of c̈ (m/s²) and its m̈
    column (m/kg), inertia I_C and İ_C about C (6-tuples, kg·m², kg·m²/s), the
    non-gravitational acceleration of C (m/s², stack axes) and motion_rate, the share of İ_C
    that parts moving in the structure make (a panel swinging), not the flow: the
    ``mass_flow`` torque is −(İ_C − motion_rate) ω. 3-vectors are tuples."""

    x: float
    mdot: float
    mddot: float
    omega: tuple
    mass: float
    com: tuple
    com_rate: tuple
    com_accel: tuple
    com_accel_m: tuple
    inertia: tuple
    inertia_rate: tuple
    accel: tuple = ZERO
    motion_rate: tuple = (0.0,) * 6


ZERO6 = (0.0,) * 6


class StatePart:
    """What every part offers the hub; the defaults are a part that does not do it.

    The equations: ``state_size``, ``initial_state()`` and ``reset()`` (its inputs at t = 0);
    ``adjust(inst, y)`` moves the hub's mass, COM and inertia for the part's states y (only
    parts that move mass);
    ``terms(inst, y)`` -> Terms; ``derivative(y, accelerations)`` -> ẏ; ``jumped(y, jumps)``
    -> y after an impulse; ``momentum(inst, y)`` -> h (for outputs).

    The rest, each read once per sample or per step:
    ``loads(inst)`` -> ({source: force N}, {source: torque N·m}), stack axes, about the
    adjusted COM: what the part pushes on the stack with (a thruster's thrust);
    ``plumes()`` -> the thrusters firing now, for the environment's plume model;
    ``energy(inst, y)`` -> (kinetic J beyond ½ ωᵀ I_C ω, potential J), None for none;
    ``outputs(inst, y)`` -> {Sample field: value} (dynamics/output.py);
    ``labels()`` -> a name per state, for messages; ``problem(y)`` -> why y is no longer in
    the part's model, or None; ``drawn(y)`` -> [(tank index, kg)] the part took out of the
    stack (an open system: propellant expelled); ``com_accel(inst, y, ydot)`` -> the part of
    c̈ (m/s², stack axes) its accelerations make (for the accelerometer), None for none;
    ``turned(y)`` -> {plate owner: (R rows, pivot m)}: plates the part has turned (a hinged
    panel's), for the environment;
    ``mode()`` / ``set_mode(m)``: a discrete state outside y (which thrusters fire, the
    wheels' held command), saved with each sample so that outputs are computed later in the
    mode they had.

    A *rotor* (``rotor = True``: constant mass properties, momentum along fixed axes) also
    offers the gyrostat form (``spin_inertia``, ``gyrostat(ω, y)``, ``rates(ω̇, y, net)``):
    when every part is a rotor the hub takes that cheaper, equal form (simulation/rhs.py).
    """

    name = 'part'
    state_size = 0
    rotor = False

    def initial_state(self):
        return (0.0,) * self.state_size

    def reset(self):
        """Back to the inputs of t = 0 (no command held, no thruster firing)."""

    def adjust(self, inst, y):
        pass

    def momentum(self, inst, y):
        return ZERO

    def jumped(self, y, jumps):
        return y

    def loads(self, inst):
        return {}, {}

    def plumes(self):
        return ()

    def energy(self, inst, y):
        return None  # or (kinetic, potential)

    def outputs(self, inst, y):
        return {}

    def labels(self):
        return tuple(f'{self.name} {i}' for i in range(self.state_size))

    def problem(self, y):
        return None

    def drawn(self, y):
        return ()

    def com_accel(self, inst, y, ydot):
        return None  # or a 3-tuple

    def turned(self, y):
        return {}

    def mode(self):
        return ()

    def set_mode(self, mode):
        pass


def total(vectors, start=None):
    """Σ of 3-tuples (start + Σ when start is given); ZERO for none. Summed from the first
    term, not from ZERO: x + 0.0 turns −0.0 into 0.0, and the outputs keep their bits."""
    out = start
    for v in vectors:
        out = v if out is None else _add(out, v)
    return ZERO if out is None else out


@dataclass
class Terms:
    """One effector's part of the coupled equations, already reduced to the hub's three rows
    (Basilisk's back-substitution): its rows R ω̇ + B a = f are solved for a = B⁻¹ (f − R ω̇),
    which leaves the hub with (I_C − G B⁻¹ R) ω̇ = rhs − G B⁻¹ f, and ``back`` recovers a."""

    h: tuple                       # N·m·s, momentum about C beyond I_C ω
    hdot0: tuple                   # its rate without the a and m̈ parts
    hdot_m: tuple = ZERO           # ∂ḣ/∂m̈
    inertia_shift: tuple = ZERO6   # G B⁻¹ R (6-tuple)
    torque_shift: tuple = ZERO     # G B⁻¹ f⁰
    torque_shift_m: tuple = ZERO   # G B⁻¹ ∂f/∂m̈
    back: object = None            # back(ω̇, m̈ or step, impulse) -> accelerations (or jumps)


class Coupling:
    """Assembles and solves the coupled rows of the hub and its effectors."""

    def __init__(self, effectors):
        self.effectors = tuple(effectors)
        self.sizes = [e.state_size for e in self.effectors]
        self.offsets = [sum(self.sizes[:i]) for i in range(len(self.sizes) + 1)]
        # (part, start, stop) of the parts that do each thing: the per-stage loops skip the
        # rest (a default returns nothing)
        self._doing = {name: tuple((e, a, b) for e, a, b in zip(
            self.effectors, self.offsets, self.offsets[1:])
            if getattr(type(e), name) is not getattr(StatePart, name))
            for name in ('loads', 'plumes', 'energy', 'problem', 'drawn', 'com_accel',
                         'turned')}

    def split(self, y):
        return [y[a:b] for a, b in zip(self.offsets, self.offsets[1:])]

    def span(self, part):
        """(start, stop) of part's states within the parts' states."""
        i = self.effectors.index(part)
        return self.offsets[i], self.offsets[i + 1]

    @property
    def rotors(self):
        """True when every part is a rotor (and there is one): the gyrostat form holds."""
        return bool(self.effectors) and all(e.rotor for e in self.effectors)

    def loads(self, inst):
        """({source: force}, {source: torque}) of every part, in the parts' order."""
        forces, torques = {}, {}
        for e, _, _ in self._doing['loads']:
            f, t = e.loads(inst)
            forces.update(f)
            torques.update(t)
        return forces, torques

    def plumes(self):
        return sum((e.plumes() for e, _, _ in self._doing['plumes']), ())

    def energy(self, inst, y):
        """(kinetic J beyond ½ ωᵀ I_C ω, potential J) of every part, at the adjusted inst."""
        kinetic = potential = 0.0
        for e, a, b in self._doing['energy']:
            both = e.energy(inst, y[a:b])
            if both is not None:
                kinetic, potential = kinetic + both[0], potential + both[1]
        return kinetic, potential

    def outputs(self, inst, y):
        out = {}
        for e, ye in zip(self.effectors, self.split(y)):
            out.update(e.outputs(inst, ye))
        return out

    def labels(self):
        return sum((tuple(e.labels()) for e in self.effectors), ())

    def problem(self, y):
        """The first part's reason its states left its model, or None."""
        for e, a, b in self._doing['problem']:
            problem = e.problem(y[a:b])
            if problem:
                return problem
        return None

    def drawn(self, y):
        """[(tank index, kg)] taken out of the stack by the parts."""
        return [d for e, a, b in self._doing['drawn'] for d in e.drawn(y[a:b])]

    def turned(self, y):
        """{plate owner: (R rows, pivot)} of every plate the parts turned; None for none."""
        out = {}
        for e, a, b in self._doing['turned']:
            out.update(e.turned(y[a:b]))
        return out or None

    def mode(self):
        return tuple(e.mode() for e in self.effectors)

    def set_mode(self, modes):
        for e, m in zip(self.effectors, modes):
            e.set_mode(m)

    def com_accel(self, inst, y, ydot, start):
        """start + Σ the parts' shares of c̈ (m/s², stack axes) for their state rates ydot."""
        shares = (e.com_accel(inst, y[a:b], ydot[a:b]) for e, a, b in self._doing['com_accel'])
        return total((a for a in shares if a is not None), start)

    def initial_state(self):
        return sum((e.initial_state() for e in self.effectors), ())

    def jumped(self, y, jumps):
        """The effector states y after an impulse's jumps (``impulse``)."""
        return sum((e.jumped(ye, d) for e, ye, d in zip(self.effectors, self.split(y), jumps)),
                   ())

    def adjust(self, inst, y):
        """Move inst's COM and inertia for the effector states y (before the environment,
        which needs them)."""
        for e, ye in zip(self.effectors, self.split(y)):
            e.adjust(inst, ye)

    def terms(self, inst, y):
        """Each effector's Terms at the adjusted inst."""
        return [e.terms(inst, ye) for e, ye in zip(self.effectors, self.split(y))]

    def internal(self, inst, y):
        """Σ h_e (N·m·s, stack axes) at the adjusted inst, without the equations' terms."""
        h = ZERO
        for e, ye in zip(self.effectors, self.split(y)):
            h = _add(h, e.momentum(inst, ye))
        return h

    def momentum(self, inst, terms):
        """H (3-tuple, N·m·s) about C, stack axes."""
        h = sym_times(inst.inertia, inst.omega)
        for t in terms:
            h = _add(h, t.h)
        return h

    def accelerations(self, inst, terms, torque):
        """(ω̇, [a_e]) from the hub's reduced rows, then each effector's back-substitution."""
        wx, wy, wz = inst.omega
        mddot = inst.mddot
        i = inst.inertia
        hx = i[0] * wx + i[3] * wy + i[4] * wz
        hy = i[3] * wx + i[1] * wy + i[5] * wz
        hz = i[4] * wx + i[5] * wy + i[2] * wz
        d = inst.inertia_rate
        rx = torque[0] - (d[0] * wx + d[3] * wy + d[4] * wz)
        ry = torque[1] - (d[3] * wx + d[1] * wy + d[5] * wz)
        rz = torque[2] - (d[4] * wx + d[5] * wy + d[2] * wz)
        for t in terms:
            h, g, gm, u, um = t.h, t.hdot0, t.hdot_m, t.torque_shift, t.torque_shift_m
            hx, hy, hz = hx + h[0], hy + h[1], hz + h[2]
            rx -= g[0] + u[0] + mddot * (gm[0] + um[0])
            ry -= g[1] + u[1] + mddot * (gm[1] + um[1])
            rz -= g[2] + u[2] + mddot * (gm[2] + um[2])
        rot = (rx - (wy * hz - wz * hy), ry - (wz * hx - wx * hz), rz - (wx * hy - wy * hx))
        w_dot = sym_times(inverse6(self._reduced(inst, terms)), rot)
        return w_dot, [t.back(w_dot, mddot) if t.back else () for t in terms]

    def impulse(self, inst, terms, jump):
        """(Δω, [Δ rates]) for a step of jump kg/s in ṁ: the m̈ columns integrated over it."""
        rot = ZERO
        for t in terms:
            rot = _sub(rot, _scale(jump, _add(t.hdot_m, t.torque_shift_m)))
        d_omega = sym_times(inverse6(self._reduced(inst, terms)), rot)
        return d_omega, [t.back(d_omega, jump, True) if t.back else () for t in terms]

    def kick(self, inst, terms, dh):
        """(Δω, [Δ rates]) for a step dh of the effectors' momentum over an instant."""
        d_omega = sym_times(inverse6(self._reduced(inst, terms)), _scale(-1.0, dh))
        return d_omega, [t.back(d_omega, 0.0, True) if t.back else () for t in terms]

    @staticmethod
    def _reduced(inst, terms):
        """I_C − Σ G B⁻¹ R: the hub's inertia with the effectors' own motion eliminated."""
        return _lin6((1.0, inst.inertia), *((-1.0, t.inertia_shift) for t in terms))
