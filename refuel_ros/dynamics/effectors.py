"""Internal momentum sources of the stack ("state effectors", as Basilisk calls them).

The *hub* is the thesis's rigid stack: structure, line mass and tank propellant at the tank
centroids, with propellant moved between tanks at the flow ṁ. An *effector* holds momentum
relative to the hub's structure: the propellant flowing through the line, slosh masses, (issue
11) reaction wheels. About the system COM C, in stack axes,

    H = I_C ω + Σ_e h_e

and the motion obeys dH/dt|_eci = τ_ext (a closed system), i.e. in stack axes

    I_C ω̇ + Σ_e G_e a_e = τ − İ_C ω − ω × H − Σ_e (ḣ⁰_e + m̈ ∂ḣ_e/∂m̈)       rotational rows
    G_eᵀ ω̇ + M_e a_e   = f⁰_e + m̈ ∂f_e/∂m̈                                 each effector's rows

a_e are the effector's accelerations (none for the line) and ḣ_e = ḣ⁰_e + G_e a_e + m̈ ∂ḣ_e/∂m̈.
The matrix is a mass matrix (symmetric positive definite), so one small solve gives ω̇ and
every a_e. A step Δṁ of the flow is the same system integrated over an instant: the jump
[Δω, Δa-rates] solves the same matrix against Δṁ times the m̈ columns (``Coupling.impulse``),
which keeps R (I_C ω + Σ h_e) continuous. Derivation and assumptions: docs/physics.md.

Every effector implements ``state_size``, ``initial_state()``, ``adjust(inst, y)`` (only those
that move mass change the hub's COM and inertia) and ``terms(inst, y)`` -> Terms, and
``derivative(y, accelerations)``.
"""
from dataclasses import dataclass

import numpy as np

ZERO = (0.0, 0.0, 0.0)
# Plain floats and tuples throughout, as in eom.py: on 3-vectors numpy's call overhead costs
# more than the arithmetic (np.cross alone took 90 µs), and this runs four times per RK4 step.
# Symmetric tensors are 6-tuples (xx, yy, zz, xy, xz, yz).


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """a × b of 3-sequences, as a tuple."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def sym_times(s, v):
    """6-tuple symmetric tensor times a vector."""
    return (s[0] * v[0] + s[3] * v[1] + s[4] * v[2], s[3] * v[0] + s[1] * v[1] + s[5] * v[2],
            s[4] * v[0] + s[5] * v[1] + s[2] * v[2])


def parallel6(q):
    """S(q) = |q|² E − q qᵀ (m²) as a 6-tuple."""
    x, y, z = q
    return (y * y + z * z, x * x + z * z, x * x + y * y, -x * y, -x * z, -y * z)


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


def rows6(s):
    """6-tuple -> 3×3 rows."""
    return ((s[0], s[3], s[4]), (s[3], s[1], s[5]), (s[4], s[5], s[2]))


@dataclass
class Instant:
    """The hub at one instant, stack axes: x (kg moved), ṁ, m̈ (kg/s, kg/s²), ω (rad/s),
    total mass M (kg), COM c (m) and its rate ċ (m/s), the known part of c̈ (m/s²) and its m̈
    column (m/kg), inertia I_C and İ_C about C (6-tuples, kg·m², kg·m²/s), and the
    non-gravitational acceleration of C (m/s², stack axes). 3-vectors are tuples."""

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


@dataclass
class Terms:
    """One effector's part of the coupled equations (n: its accelerations)."""

    h: tuple                  # N·m·s, momentum about C beyond I_C ω
    hdot0: tuple              # its rate without the a and m̈ parts
    hdot_m: tuple = ZERO      # ∂ḣ/∂m̈
    coupling: tuple = ()      # G: n columns ∂ḣ/∂a_i (3-tuples)
    rows: tuple = ()          # the ω̇ coefficients of its own n rows (3-tuples)
    block: tuple = ()         # its n rows' coefficients of its own accelerations (n × n)
    force0: tuple = ()        # f⁰ (n)
    force_m: tuple = ()       # ∂f/∂m̈ (n)


def line_moment(waypoints):
    """(∫ r × dr, r_end − r_start) of a polyline (m², m): for a segment a -> b, r × dr is
    a × b ds, so the integral is Σ a_i × a_{i+1} exactly."""
    p = [tuple(float(c) for c in w) for w in waypoints]
    area = ZERO
    for a, b in zip(p, p[1:]):
        area = _add(area, cross(a, b))
    return area, _sub(p[-1], p[0])


class TransferLine:
    """Propellant flowing through the line from donor to receiver (no states).

    h = ṁ ∫_line (r − c) × dr = ṁ (A − c × ΔP): steady incompressible flow, independent of the
    pipe's area and density (PHYSICS.md §1.7). ḣ = m̈ (A − c × ΔP) − ṁ ċ × ΔP.
    """

    state_size = 0

    def __init__(self, waypoints):
        self.area, self.span = line_moment(waypoints)

    def initial_state(self):
        return ()

    def adjust(self, inst, y):
        pass

    def lever(self, com):
        """∫ (r − c) × dr (m²) for COM c."""
        return _sub(self.area, cross(com, self.span))

    def terms(self, inst, y):
        lever = self.lever(inst.com)
        return Terms(h=_scale(inst.mdot, lever),
                     hdot0=_scale(-inst.mdot, cross(inst.com_rate, self.span)), hdot_m=lever)

    def derivative(self, y, accelerations):
        return ()


@dataclass(frozen=True)
class SloshMass:
    """One tank's slosh mass: tank index, mass fraction of its fuel, natural frequency (rad/s),
    damping ratio, centroid p (m, stack) and unit axes (n, 3) it moves along."""

    tank: int
    fraction: float
    omega_n: float
    zeta: float
    centroid: tuple
    axes: tuple


class Slosh:
    """Spring-mass-damper slosh (NASA SP-106; Basilisk's linearSpringMassDamper), one mass per
    tank moving along orthonormal axes through the tank centroid.

    m_s = fraction × the tank's fuel, k = m_s ω_n², c = 2 ζ m_s ω_n; the rest of the tank's
    fuel stays at the centroid with the tank model's inertia. Mass joins or leaves m_s with its
    velocity (no thrust on it). States: every displacement σ (m), then every rate σ̇ (m/s),
    axis by axis in tank order (``owner`` maps an axis to its mass).
    """

    def __init__(self, masses, fuel0, fuel_direction, tank_position, tank_unit_inertia,
                 flowing, shift):
        self.masses = tuple(masses)
        self.axes = tuple(tuple(float(c) for c in a) for m in self.masses for a in m.axes)
        self.owner = tuple(k for k, m in enumerate(self.masses) for _ in m.axes)
        self.n = len(self.owner)
        self.state_size = 2 * self.n
        tanks = [m.tank for m in self.masses]
        self._fuel0 = tuple(float(fuel0[t]) * m.fraction for t, m in zip(tanks, self.masses))
        self._per_flow = tuple(float(fuel_direction[t]) * m.fraction
                               for t, m in zip(tanks, self.masses))
        self._pos = tuple(tuple(float(c) for c in tank_position[t]) for t in tanks)
        self._unit = tuple(_six(tank_unit_inertia[t]) for t in tanks)
        self._stiff = tuple(self.masses[k].omega_n ** 2 for k in self.owner)
        self._damp = tuple(2.0 * self.masses[k].zeta * self.masses[k].omega_n
                           for k in self.owner)
        # the flowing tanks, for İ: (ṁ per unit flow, centroid, Ĵ, slosh fraction, mass index)
        self._flowing = tuple(
            (float(fuel_direction[t]), tuple(float(c) for c in tank_position[t]),
             _six(tank_unit_inertia[t]),
             self.masses[tanks.index(t)].fraction if t in tanks else 0.0,
             tanks.index(t) if t in tanks else None) for t in flowing)
        self._gram = tuple(tuple(_dot(a, b) for b in self.axes) for a in self.axes)

    def initial_state(self):
        return (0.0,) * self.state_size

    def mass(self, x):
        """Slosh masses (kg) after x kg moved."""
        return tuple(f + x * d for f, d in zip(self._fuel0, self._per_flow))

    def displacements(self, y):
        """(s, ṡ): per mass, displacement (m) and rate (m/s) as 3-tuples, stack axes."""
        k = len(self.masses)
        s, v = [ZERO] * k, [ZERO] * k
        for i, (owner, e) in enumerate(zip(self.owner, self.axes)):
            s[owner] = _add(s[owner], _scale(y[i], e))
            v[owner] = _add(v[owner], _scale(y[self.n + i], e))
        return s, v

    def adjust(self, inst, y):
        """Move the hub's COM and inertia for the displaced slosh masses (exact, not small).

        About the stack origin I_O = I_C + M S(c); each mass moves from p_k to p_k + s_k and
        takes no tank inertia Ĵ_k with it. İ_C = Σ_parts [J̇_i + ṁ_i S(ρ_i)] plus m_k Ṡ(ρ_k) for
        the masses moving in the structure (PHYSICS.md §1.4). Written out in floats: this
        runs at every integrator stage."""
        x, mdot, big_m = inst.x, inst.mdot, inst.mass
        m = self.mass(x)
        s, v = self.displacements(y)
        c0 = inst.com
        fx = fy = fz = 0.0
        for mk, sk in zip(m, s):
            fx += mk * sk[0]
            fy += mk * sk[1]
            fz += mk * sk[2]
        com = (c0[0] + fx / big_m, c0[1] + fy / big_m, c0[2] + fz / big_m)
        pairs = [(1.0, inst.inertia), (big_m, parallel6(c0)), (-big_m, parallel6(com))]
        moved, rho = [], []
        for mk, p, sk, unit in zip(m, self._pos, s, self._unit):
            q = (p[0] + sk[0], p[1] + sk[1], p[2] + sk[2])
            moved.append(q)
            rho.append((q[0] - com[0], q[1] - com[1], q[2] - com[2]))
            pairs += [(mk, parallel6(q)), (-mk, parallel6(p)), (-mk, unit)]
        rate = []
        for per_flow, p, unit, f, k in self._flowing:
            r = per_flow * mdot
            rate += [(r * (1.0 - f), unit),
                     (r * (1.0 - f), parallel6((p[0] - com[0], p[1] - com[1], p[2] - com[2])))]
            if k is not None:
                rate.append((r * f, parallel6(rho[k])))
        rx = ry = rz = ax = ay = az = bx = by = bz = 0.0
        for mk, r, vk, fk, sk in zip(m, rho, v, self._per_flow, s):
            d = 2.0 * (r[0] * vk[0] + r[1] * vk[1] + r[2] * vk[2])
            rate.append((mk, (d - 2.0 * r[0] * vk[0], d - 2.0 * r[1] * vk[1],
                              d - 2.0 * r[2] * vk[2], -(r[0] * vk[1] + r[1] * vk[0]),
                              -(r[0] * vk[2] + r[2] * vk[0]), -(r[1] * vk[2] + r[2] * vk[1]))))
            rk = fk * mdot  # ṁ_k = f_k ṁ_tank
            rx += rk * sk[0] + mk * vk[0]
            ry += rk * sk[1] + mk * vk[1]
            rz += rk * sk[2] + mk * vk[2]
            ax += 2.0 * rk * vk[0]
            ay += 2.0 * rk * vk[1]
            az += 2.0 * rk * vk[2]
            bx += fk * sk[0]
            by += fk * sk[1]
            bz += fk * sk[2]
        inst.com, inst.inertia, inst.inertia_rate = com, _lin6(*pairs), _lin6(*rate)
        inv = 1.0 / big_m
        cr, ca, cm = inst.com_rate, inst.com_accel, inst.com_accel_m
        inst.com_rate = (cr[0] + inv * rx, cr[1] + inv * ry, cr[2] + inv * rz)
        inst.com_accel = (ca[0] + inv * ax, ca[1] + inv * ay, ca[2] + inv * az)
        inst.com_accel_m = (cm[0] + inv * bx, cm[1] + inv * by, cm[2] + inv * bz)
        self._cache = (m, tuple(f * mdot for f in self._per_flow), rho, v)

    def terms(self, inst, y):
        """Rows of each slosh axis: m_k e·(a_C + ω̇×ρ + ω×(ω×ρ) + 2ω×ρ̇ + ρ̈) = −kσ − cσ̇."""
        m, mdot, rho, v = self._cache
        w, cr, ca, cm = inst.omega, inst.com_rate, inst.com_accel, inst.com_accel_m
        wx, wy, wz = w
        hx = hy = hz = gx = gy = gz = 0.0
        known = []
        for mk, rk, r, vk in zip(m, mdot, rho, v):
            rv = cross(r, vk)
            cv = cross(cr, vk)
            hx += mk * rv[0]
            hy += mk * rv[1]
            hz += mk * rv[2]
            gx += rk * rv[0] - mk * cv[0]
            gy += rk * rv[1] - mk * cv[1]
            gz += rk * rv[2] - mk * cv[2]
            wr = cross(w, r)
            ux, uy, uz = vk[0] - cr[0], vk[1] - cr[1], vk[2] - cr[2]
            acc = inst.accel
            known.append((acc[0] + wy * wr[2] - wz * wr[1] + 2.0 * (wy * uz - wz * uy) - ca[0],
                          acc[1] + wz * wr[0] - wx * wr[2] + 2.0 * (wz * ux - wx * uz) - ca[1],
                          acc[2] + wx * wr[1] - wy * wr[0] + 2.0 * (wx * uy - wy * ux) - ca[2]))
        # Each row is divided by its m_k, so that an empty tank's massless slosh stays defined
        # (its rows keep k/m_k = ω_n² and c/m_k = 2ζω_n; it no longer moves the stack).
        rows, coupling, force0, force_m = [], [], [], []
        n = self.n
        for i, (k, e) in enumerate(zip(self.owner, self.axes)):
            r = rho[k]
            row = (r[1] * e[2] - r[2] * e[1], r[2] * e[0] - r[0] * e[2], r[0] * e[1] - r[1] * e[0])
            rows.append(row)
            coupling.append((m[k] * row[0], m[k] * row[1], m[k] * row[2]))
            q = known[k]
            force0.append(-(self._stiff[i] * y[i] + self._damp[i] * y[n + i]
                            + e[0] * q[0] + e[1] * q[1] + e[2] * q[2]))
            force_m.append(e[0] * cm[0] + e[1] * cm[1] + e[2] * cm[2])
        inv = 1.0 / inst.mass
        mo = [m[k] for k in self.owner]
        gram = self._gram
        block = tuple(tuple((1.0 if i == j else 0.0) - mo[j] * gram[i][j] * inv
                            for j in range(n)) for i in range(n))
        return Terms(h=(hx, hy, hz), hdot0=(gx, gy, gz), coupling=tuple(coupling),
                     rows=tuple(rows), block=block, force0=tuple(force0),
                     force_m=tuple(force_m))

    def derivative(self, y, accelerations):
        return tuple(y[self.n:]) + tuple(accelerations)

    def potential(self, x, y):
        """Spring energy ½ Σ k σ² (J)."""
        m = self.mass(x)
        return sum(0.5 * m[k] * stiff * y[i] ** 2
                   for i, (k, stiff) in enumerate(zip(self.owner, self._stiff)))

    def kinetic(self, inst, y):
        """Slosh part of the kinetic energy about C beyond ½ ωᵀ I_C ω (J), exact at ṁ = 0:
        ω·Σ m ρ×ṡ + ½ Σ m |ṡ|² − ½ |Σ m ṡ|² / M."""
        m, _, rho, v = self._cache
        first, spin, own = ZERO, ZERO, 0.0
        for mk, r, vk in zip(m, rho, v):
            first = _add(first, _scale(mk, vk))
            spin = _add(spin, _scale(mk, cross(r, vk)))
            own += 0.5 * mk * _dot(vk, vk)
        return _dot(inst.omega, spin) + own - 0.5 * _dot(first, first) / inst.mass


def _six(matrix):
    m = np.asarray(matrix, dtype=float)
    return (float(m[0, 0]), float(m[1, 1]), float(m[2, 2]), float(m[0, 1]), float(m[0, 2]),
            float(m[1, 2]))


class Coupling:
    """Assembles and solves the coupled rows of the hub and its effectors."""

    def __init__(self, effectors):
        self.effectors = tuple(effectors)
        self.sizes = [e.state_size for e in self.effectors]
        self.offsets = [sum(self.sizes[:i]) for i in range(len(self.sizes) + 1)]

    def split(self, y):
        return [y[a:b] for a, b in zip(self.offsets, self.offsets[1:])]

    def adjust(self, inst, y):
        """Move inst's COM and inertia for the effector states y (before the environment,
        which needs them)."""
        for e, ye in zip(self.effectors, self.split(y)):
            e.adjust(inst, ye)

    def terms(self, inst, y):
        """Each effector's Terms at the adjusted inst."""
        return [e.terms(inst, ye) for e, ye in zip(self.effectors, self.split(y))]

    def momentum(self, inst, terms):
        """H (3-tuple, N·m·s) about C, stack axes."""
        h = sym_times(inst.inertia, inst.omega)
        for t in terms:
            h = _add(h, t.h)
        return h

    def accelerations(self, inst, terms, torque):
        """(ω̇, [a_e]) from the coupled rows."""
        w = inst.omega
        rot = _sub(_sub(tuple(torque), sym_times(inst.inertia_rate, w)),
                   cross(w, self.momentum(inst, terms)))
        for t in terms:
            rot = _sub(rot, _add(t.hdot0, _scale(inst.mddot, t.hdot_m)))
        rhs = list(rot)
        for t in terms:
            rhs += [f + inst.mddot * g for f, g in zip(t.force0, t.force_m)]
        return self._solve(inst, terms, rhs)

    def impulse(self, inst, terms, jump):
        """(Δω, [Δ rates]) for a step of jump kg/s in ṁ: the m̈ columns integrated over it."""
        rot = ZERO
        for t in terms:
            rot = _sub(rot, _scale(jump, t.hdot_m))
        rhs = list(rot)
        for t in terms:
            rhs += [jump * g for g in t.force_m]
        return self._solve(inst, terms, rhs)

    def _solve(self, inst, terms, rhs):
        cols = [g for t in terms for g in t.coupling]
        n = len(cols)
        a = [list(r) for r in rows6(inst.inertia)]
        for r in range(3):
            a[r] += [g[r] for g in cols]
        i = 0
        for t in terms:
            for row, g in zip(t.block, t.rows):
                a.append(list(g) + [0.0] * i + list(row) + [0.0] * (n - i - len(row)))
            i += len(t.block)
        x = solve_small(a, rhs)
        out, i = [], 3
        for t in terms:
            k = len(t.coupling)
            out.append(x[i:i + k])
            i += k
        return tuple(x[:3]), out


def solve_small(a, b):
    """x with a x = b for a small dense system (lists; a is overwritten): a mass matrix with
    rows scaled by positive numbers, on which Gaussian elimination needs no pivoting."""
    n = len(b)
    b = list(b)
    for c in range(n):
        pivot = a[c]
        d = pivot[c]
        if not d > 0.0:
            raise ZeroDivisionError('the coupled mass matrix is not positive definite')
        for r in range(c + 1, n):
            row = a[r]
            f = row[c] / d
            if f:
                for k in range(c + 1, n):
                    row[k] -= f * pivot[k]
                b[r] -= f * b[c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        row = a[r]
        acc = b[r]
        for k in range(r + 1, n):
            acc -= row[k] * x[k]
        x[r] = acc / row[r]
    return x
