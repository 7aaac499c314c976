"""Slosh: one spring-mass-damper per tank, a state part (docs/physics.md, slosh)."""
import math
from dataclasses import dataclass

from .eom import inverse6, sym6
from .parts import StatePart, Terms, _lin6, sym_times
from .vec import ZERO, add as _add, cross, dot as _dot, scale as _scale


@dataclass(frozen=True)
class SloshMass:
    """One tank's slosh mass: tank index, mass fraction of its fuel, natural frequency (rad/s),
    damping ratio, centroid p (m, stack), unit axes (n, 3) it moves along, and the distance
    (m) from the centroid at which it has left its tank (the model then no longer holds)."""

    tank: int
    fraction: float
    omega_n: float
    zeta: float
    centroid: tuple
    axes: tuple
    reach: float = float('inf')


class Slosh(StatePart):
    """Spring-mass-damper slosh (NASA SP-106; Basilisk's linearSpringMassDamper), one mass per
    tank moving along orthonormal axes through the tank centroid.

    m_s = fraction × the tank's fuel, k = m_s ω_n², c = 2 ζ m_s ω_n; the rest of the tank's
    fuel stays at the centroid with the tank model's inertia. Mass joins or leaves m_s with its
    velocity (no thrust on it). States: every displacement σ (m), then every rate σ̇ (m/s),
    axis by axis in tank order (``owner`` maps an axis to its mass).
    """

    name = 'slosh'

    def __init__(self, masses, fuel0, fuel_direction, tank_position, tank_unit_inertia,
                 flowing, shift, names=(), tank_names=()):
        """names: a label per state axis ('tank.x'); tank_names: by tank index."""
        self.masses = tuple(masses)
        self.names = tuple(names)
        self.tank_names = tuple(tank_names)
        self.axes = tuple(tuple(float(c) for c in a) for m in self.masses for a in m.axes)
        self.owner = tuple(k for k, m in enumerate(self.masses) for _ in m.axes)
        self.n = len(self.owner)
        self.state_size = 2 * self.n
        tanks = [m.tank for m in self.masses]
        self._fuel0 = tuple(float(fuel0[t]) * m.fraction for t, m in zip(tanks, self.masses))
        self._per_flow = tuple(float(fuel_direction[t]) * m.fraction
                               for t, m in zip(tanks, self.masses))
        self._pos = tuple(tuple(float(c) for c in tank_position[t]) for t in tanks)
        self._unit = tuple(sym6(tank_unit_inertia[t]) for t in tanks)
        self._stiff = tuple(self.masses[k].omega_n ** 2 for k in self.owner)
        self._damp = tuple(2.0 * self.masses[k].zeta * self.masses[k].omega_n
                           for k in self.owner)
        # the flowing tanks, for İ: (ṁ per unit flow, centroid, Ĵ, slosh fraction, mass index)
        self._flowing = tuple(
            (float(fuel_direction[t]), tuple(float(c) for c in tank_position[t]),
             sym6(tank_unit_inertia[t]),
             self.masses[tanks.index(t)].fraction if t in tanks else 0.0,
             tanks.index(t) if t in tanks else None) for t in flowing)
        # per mass: centroid, fuel-share at x = 0 and per kg moved, and its (column, axis)s
        self._layout = tuple(
            (self._pos[k], self._fuel0[k], self._per_flow[k],
             tuple((c,) + self.axes[c] for c in range(self.n) if self.owner[c] == k))
            for k in range(len(self.masses)))
        # Σ m_k Ĵ_k = ja + x jb: the tank inertia the slosh masses do not take with them
        self._unit_sum = (_lin6(*zip(self._fuel0, self._unit)),
                          _lin6(*zip(self._per_flow, self._unit)))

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

        I_C = I_hub − Σ m_k Ĵ_k + Σ m_k [S(p_k + s_k) − S(p_k)] − M [S(c) − S(c_hub)]: each mass
        moves from its centroid p_k to p_k + s_k and takes no tank inertia Ĵ_k with it.
        İ_C = Σ_parts [J̇_i + ṁ_i S(ρ_i)] plus m_k Ṡ(ρ_k) for the masses moving in the structure
        (PHYSICS.md §1.4). Written out in floats: this runs at every integrator stage."""
        x, mdot, big_m = inst.x, inst.mdot, inst.mass
        n = self.n
        inv = 1.0 / big_m
        c0x, c0y, c0z = inst.com
        ja, jb = self._unit_sum
        i0, i1, i2, i3, i4, i5 = inst.inertia
        i0 -= ja[0] + x * jb[0]
        i1 -= ja[1] + x * jb[1]
        i2 -= ja[2] + x * jb[2]
        i3 -= ja[3] + x * jb[3]
        i4 -= ja[4] + x * jb[4]
        i5 -= ja[5] + x * jb[5]
        dx = dy = dz = rx = ry = rz = ax = ay = az = bx = by = bz = 0.0
        m, moved, vel = [], [], []
        for (px, py, pz), f0, fk, cols in self._layout:
            mk = f0 + x * fk
            rk = fk * mdot  # ṁ_k = f_k ṁ_tank
            sx = sy = sz = vx = vy = vz = 0.0
            for c, ex, ey, ez in cols:
                a, b = y[c], y[n + c]
                sx += a * ex
                sy += a * ey
                sz += a * ez
                vx += b * ex
                vy += b * ey
                vz += b * ez
            # m_k [S(p + s) − S(p)]
            i0 += mk * (2.0 * (py * sy + pz * sz) + sy * sy + sz * sz)
            i1 += mk * (2.0 * (px * sx + pz * sz) + sx * sx + sz * sz)
            i2 += mk * (2.0 * (px * sx + py * sy) + sx * sx + sy * sy)
            i3 -= mk * (px * sy + sx * py + sx * sy)
            i4 -= mk * (px * sz + sx * pz + sx * sz)
            i5 -= mk * (py * sz + sy * pz + sy * sz)
            dx += mk * sx
            dy += mk * sy
            dz += mk * sz
            rx += rk * sx + mk * vx
            ry += rk * sy + mk * vy
            rz += rk * sz + mk * vz
            ax += 2.0 * rk * vx
            ay += 2.0 * rk * vy
            az += 2.0 * rk * vz
            bx += fk * sx
            by += fk * sy
            bz += fk * sz
            m.append(mk)
            moved.append((px + sx, py + sy, pz + sz))
            vel.append((vx, vy, vz))
        dx, dy, dz = dx * inv, dy * inv, dz * inv
        # − M [S(c) − S(c_hub)], c = c_hub + d
        i0 -= big_m * (2.0 * (c0y * dy + c0z * dz) + dy * dy + dz * dz)
        i1 -= big_m * (2.0 * (c0x * dx + c0z * dz) + dx * dx + dz * dz)
        i2 -= big_m * (2.0 * (c0x * dx + c0y * dy) + dx * dx + dy * dy)
        i3 += big_m * (c0x * dy + dx * c0y + dx * dy)
        i4 += big_m * (c0x * dz + dx * c0z + dx * dz)
        i5 += big_m * (c0y * dz + dy * c0z + dy * dz)
        cx, cy, cz = c0x + dx, c0y + dy, c0z + dz
        rho = [(qx - cx, qy - cy, qz - cz) for qx, qy, qz in moved]
        # İ_C: the flowing tanks' parts, then the masses moving in the structure
        d0 = d1 = d2 = d3 = d4 = d5 = 0.0
        for per_flow, (px, py, pz), unit, f, k in self._flowing:
            r = per_flow * mdot
            qx, qy, qz = px - cx, py - cy, pz - cz
            w = r * (1.0 - f)
            d0 += w * (unit[0] + qy * qy + qz * qz)
            d1 += w * (unit[1] + qx * qx + qz * qz)
            d2 += w * (unit[2] + qx * qx + qy * qy)
            d3 += w * (unit[3] - qx * qy)
            d4 += w * (unit[4] - qx * qz)
            d5 += w * (unit[5] - qy * qz)
            if k is not None:
                qx, qy, qz = rho[k]
                w = r * f
                d0 += w * (qy * qy + qz * qz)
                d1 += w * (qx * qx + qz * qz)
                d2 += w * (qx * qx + qy * qy)
                d3 -= w * qx * qy
                d4 -= w * qx * qz
                d5 -= w * qy * qz
        for mk, (qx, qy, qz), (vx, vy, vz) in zip(m, rho, vel):
            two = 2.0 * mk
            d0 += two * (qy * vy + qz * vz)
            d1 += two * (qx * vx + qz * vz)
            d2 += two * (qx * vx + qy * vy)
            d3 -= mk * (qx * vy + qy * vx)
            d4 -= mk * (qx * vz + qz * vx)
            d5 -= mk * (qy * vz + qz * vy)
        inst.com = (cx, cy, cz)
        inst.inertia = (i0, i1, i2, i3, i4, i5)
        inst.inertia_rate = (d0, d1, d2, d3, d4, d5)
        cr, ca, cm = inst.com_rate, inst.com_accel, inst.com_accel_m
        inst.com_rate = (cr[0] + inv * rx, cr[1] + inv * ry, cr[2] + inv * rz)
        inst.com_accel = (ca[0] + inv * ax, ca[1] + inv * ay, ca[2] + inv * az)
        inst.com_accel_m = (cm[0] + inv * bx, cm[1] + inv * by, cm[2] + inv * bz)
        self._cache = (m, [f * mdot for f in self._per_flow], rho, vel)

    def terms(self, inst, y):
        """Rows of each slosh axis, m_k e·(a_C + ω̇×ρ + ω×(ω×ρ) + 2ω×ρ̇ + ρ̈) = −kσ − cσ̇,
        divided by m_k so that an empty tank's massless slosh stays defined (its rows keep
        k/m_k = ω_n² and c/m_k = 2ζω_n; it no longer moves the stack):

            r_i·ω̇ + σ̈_i − Σ_j m_j (e_i·e_j) σ̈_j / M = f_i,   r_i = ρ_k × e_i

        so B = E − A Aᵀ D / M (A: axes as rows, D = diag m), and by Woodbury
        B⁻¹ y = y + A Q Σ_j m_j e_j y_j with Q = (M E − Σ_j m_j e_j e_jᵀ)⁻¹ (3×3): the hub's
        reduced inertia is I_C − Σ m_i r_i r_iᵀ − K Q Kᵀ with K = Σ m_i r_i e_iᵀ."""
        m, mdot, rho, v = self._cache
        wx, wy, wz = inst.omega
        crx, cry, crz = inst.com_rate
        ca, cm = inst.com_accel, inst.com_accel_m
        acc = inst.accel
        n = self.n
        hx = hy = hz = gx = gy = gz = 0.0
        known = []
        for mk, rk, (qx, qy, qz), (vx, vy, vz) in zip(m, mdot, rho, v):
            rvx, rvy, rvz = qy * vz - qz * vy, qz * vx - qx * vz, qx * vy - qy * vx
            hx += mk * rvx
            hy += mk * rvy
            hz += mk * rvz
            gx += rk * rvx - mk * (cry * vz - crz * vy)
            gy += rk * rvy - mk * (crz * vx - crx * vz)
            gz += rk * rvz - mk * (crx * vy - cry * vx)
            ux, uy, uz = wy * qz - wz * qy, wz * qx - wx * qz, wx * qy - wy * qx  # ω × ρ
            tx, ty, tz = vx - crx, vy - cry, vz - crz
            known.append((acc[0] + wy * uz - wz * uy + 2.0 * (wy * tz - wz * ty) - ca[0],
                          acc[1] + wz * ux - wx * uz + 2.0 * (wz * tx - wx * tz) - ca[1],
                          acc[2] + wx * uy - wy * ux + 2.0 * (wx * ty - wy * tx) - ca[2]))
        rows, f0, fm, mo = [], [], [], []
        p0 = p1 = p2 = inst.mass
        p3 = p4 = p5 = g0 = g1 = g2 = g3 = g4 = g5 = 0.0
        k00 = k01 = k02 = k10 = k11 = k12 = k20 = k21 = k22 = 0.0
        u0 = u1 = u2 = w0 = w1 = w2 = um0 = um1 = um2 = wm0 = wm1 = wm2 = 0.0
        for i, (k, (ex, ey, ez)) in enumerate(zip(self.owner, self.axes)):
            qx, qy, qz = rho[k]
            r0, r1, r2 = qy * ez - qz * ey, qz * ex - qx * ez, qx * ey - qy * ex
            kx, ky, kz = known[k]
            mk = m[k]
            fi = -(self._stiff[i] * y[i] + self._damp[i] * y[n + i] + ex * kx + ey * ky
                   + ez * kz)
            fmi = ex * cm[0] + ey * cm[1] + ez * cm[2]
            rows.append((r0, r1, r2))
            mo.append(mk)
            f0.append(fi)
            fm.append(fmi)
            p0 -= mk * ex * ex
            p1 -= mk * ey * ey
            p2 -= mk * ez * ez
            p3 -= mk * ex * ey
            p4 -= mk * ex * ez
            p5 -= mk * ey * ez
            g0 += mk * r0 * r0
            g1 += mk * r1 * r1
            g2 += mk * r2 * r2
            g3 += mk * r0 * r1
            g4 += mk * r0 * r2
            g5 += mk * r1 * r2
            k00 += mk * r0 * ex
            k01 += mk * r0 * ey
            k02 += mk * r0 * ez
            k10 += mk * r1 * ex
            k11 += mk * r1 * ey
            k12 += mk * r1 * ez
            k20 += mk * r2 * ex
            k21 += mk * r2 * ey
            k22 += mk * r2 * ez
            a, b = mk * fi, mk * fmi
            u0 += a * r0
            u1 += a * r1
            u2 += a * r2
            w0 += a * ex
            w1 += a * ey
            w2 += a * ez
            um0 += b * r0
            um1 += b * r1
            um2 += b * r2
            wm0 += b * ex
            wm1 += b * ey
            wm2 += b * ez
        q = inverse6((p0, p1, p2, p3, p4, p5))
        kq0 = sym_times(q, (k00, k01, k02))  # rows of K Q (Q symmetric)
        kq1 = sym_times(q, (k10, k11, k12))
        kq2 = sym_times(q, (k20, k21, k22))
        shift = (g0 + kq0[0] * k00 + kq0[1] * k01 + kq0[2] * k02,
                 g1 + kq1[0] * k10 + kq1[1] * k11 + kq1[2] * k12,
                 g2 + kq2[0] * k20 + kq2[1] * k21 + kq2[2] * k22,
                 g3 + kq0[0] * k10 + kq0[1] * k11 + kq0[2] * k12,
                 g4 + kq0[0] * k20 + kq0[1] * k21 + kq0[2] * k22,
                 g5 + kq1[0] * k20 + kq1[1] * k21 + kq1[2] * k22)
        w = (w0, w1, w2)
        wm = (wm0, wm1, wm2)
        self._back = (rows, f0, fm, mo, q)
        return Terms(h=(hx, hy, hz), hdot0=(gx, gy, gz), inertia_shift=shift,
                     torque_shift=(u0 + _dot(kq0, w), u1 + _dot(kq1, w), u2 + _dot(kq2, w)),
                     torque_shift_m=(um0 + _dot(kq0, wm), um1 + _dot(kq1, wm),
                                     um2 + _dot(kq2, wm)), back=self._back_substitute)

    def momentum(self, inst, y):
        """h = Σ m_k ρ_k × ṡ_k (N·m·s, stack axes) alone, for outputs (after adjust)."""
        m, _, rho, v = self._cache
        h = ZERO
        for mk, r, vk in zip(m, rho, v):
            h = _add(h, _scale(mk, cross(r, vk)))
        return h

    def _back_substitute(self, w_dot, scale, impulse=False):
        """a = B⁻¹ (f − R ω̇) for the ω̇ just solved (or jumps for an impulse)."""
        rows, f0, fm, mo, q = self._back
        wx, wy, wz = w_dot
        ys = [(0.0 if impulse else a0) + scale * am - (r[0] * wx + r[1] * wy + r[2] * wz)
              for a0, am, r in zip(f0, fm, rows)]
        sx = sy = sz = 0.0
        for mk, (ex, ey, ez), yi in zip(mo, self.axes, ys):
            sx += mk * yi * ex
            sy += mk * yi * ey
            sz += mk * yi * ez
        qx, qy, qz = sym_times(q, (sx, sy, sz))
        return [yi + ex * qx + ey * qy + ez * qz for yi, (ex, ey, ez) in zip(ys, self.axes)]

    def derivative(self, y, accelerations):
        return tuple(y[self.n:]) + tuple(accelerations)

    def jumped(self, y, jumps):
        """y after an impulse: the displacements stay, the rates jump."""
        return tuple(y[:self.n]) + tuple(a + b for a, b in zip(y[self.n:], jumps))

    def com_accel(self, inst, y, ydot):
        return self.com_accel_of(inst.x, inst.mass, ydot[self.n:])

    def com_accel_of(self, x, big_m, accelerations):
        """Σ m_k s̈_k / M (m/s², stack axes): the part of c̈ the solve finds, for the slosh
        accelerations σ̈ (the rest is Instant.com_accel and its m̈ column)."""
        m = self.mass(x)
        ax = ay = az = 0.0
        for k, (ex, ey, ez), a in zip(self.owner, self.axes, accelerations):
            ax, ay, az = ax + m[k] * a * ex, ay + m[k] * a * ey, az + m[k] * a * ez
        return (ax / big_m, ay / big_m, az / big_m)

    def energy(self, inst, y):
        return self.kinetic(inst, y), self.potential(inst.x, y)

    def outputs(self, inst, y):
        return {'slosh': tuple(y), 'slosh_labels': self.names}

    def labels(self):
        return tuple('slosh ' + label for label in self.names)

    def problem(self, y):
        """Why a mass has left its tank (the spring-mass model then no longer holds)."""
        s, _ = self.displacements(y)
        for (sx, sy, sz), mass in zip(s, self.masses):
            far = math.sqrt(sx * sx + sy * sy + sz * sz)
            if far > mass.reach:
                tank = self.tank_names[mass.tank] if self.tank_names else mass.tank
                return (f'the slosh mass of tank {tank!r} moved {far:.4g} m from the tank '
                        f'centroid, out of the tank ({mass.reach:.4g} m): the spring-mass '
                        'model no longer holds (a frequency too low for the rates, or a '
                        'fixed step too long for the frequency)')
        return None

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
