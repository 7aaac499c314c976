"""Hinged panels: rigid plates turning on torsional springs about their root edges, a state
part (docs/physics.md, hinged panels; Basilisk's hingedRigidBodyStateEffector).

Each panel i is a rigid body of mass m, central inertia J and centroid p on a hinge line
through the root point h along the unit axis e (both fixed in the stack). At angle θ the panel
is turned by R(θ) about e from where the scenario put it: r = p − h = R(θ) r₀, J = R J₀ Rᵀ.
The hub (mass model) holds every panel at θ = 0; ``adjust`` moves each to θ exactly.

Rows, stack axes, about the system COM C (s = h − c, e×r the tip's lever, I_O = J + m S(r)
the panel about its hinge, Ω = ω + θ̇ e):

    hub:    I_C ω̇ + Σ G_i θ̈_i = …,                      G = I_O e + m s × (e×r)
    panel:  G_iᵀ ω̇ + Σ_j B_ij θ̈_j = f_i,
            B_ij = δ_ij eᵀI_O e − m_i m_j (e×r)_i·(e×r)_j / M
            f = −kθ − cθ̇ − e·[θ̇ (e × I_OΩ − I_O (e×Ω)) + ω × I_OΩ] − m (e×r)·a_O⁰

from the panel's moment about its hinge, e·[dH_O/dt + m r × a_O] = −kθ − cθ̇, with a_O the
hinge point's acceleration (a_O⁰ its part without ω̇, θ̈ and m̈). The panels couple with one
another through C (B is full) and with the hub through ω̇ (G). The forces of the environment
act on the stack where the plates are now (``turned``), but their moment about the hinge is
not fed to the hinge row (order µN·m against the spring's N·m).
"""
import math

from .eom import inverse6, sym6
from .parts import StatePart, Terms, _lin6, sym_times
from .vec import ZERO, add, cross, dot, scale, sub


def rotation_rows(e, angle):
    """Rows of R (Rodrigues): the rotation by angle (rad) about the unit axis e."""
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    x, y, z = e
    return ((c + k * x * x, k * x * y - s * z, k * x * z + s * y),
            (k * x * y + s * z, c + k * y * y, k * y * z - s * x),
            (k * x * z - s * y, k * y * z + s * x, c + k * z * z))


def _apply(rows, v):
    return (dot(rows[0], v), dot(rows[1], v), dot(rows[2], v))


def _turn(rows, s):
    """R S Rᵀ of a symmetric 6-tuple S."""
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = rows
    xx, yy, zz, xy, xz, yz = s
    # rows of R S
    u = (a0 * xx + a1 * xy + a2 * xz, a0 * xy + a1 * yy + a2 * yz, a0 * xz + a1 * yz + a2 * zz)
    v = (b0 * xx + b1 * xy + b2 * xz, b0 * xy + b1 * yy + b2 * yz, b0 * xz + b1 * yz + b2 * zz)
    w = (c0 * xx + c1 * xy + c2 * xz, c0 * xy + c1 * yy + c2 * yz, c0 * xz + c1 * yz + c2 * zz)
    return (u[0] * a0 + u[1] * a1 + u[2] * a2, v[0] * b0 + v[1] * b1 + v[2] * b2,
            w[0] * c0 + w[1] * c1 + w[2] * c2, u[0] * b0 + u[1] * b1 + u[2] * b2,
            u[0] * c0 + u[1] * c1 + u[2] * c2, v[0] * c0 + v[1] * c1 + v[2] * c2)


def _point(v):
    """S(v) = |v|² E − v vᵀ: a unit point mass at v (6-tuple)."""
    x, y, z = v
    return (y * y + z * z, x * x + z * z, x * x + y * y, -x * y, -x * z, -y * z)


def _point_rate(v, w):
    """d/dt S(v) for v̇ = w."""
    d = 2.0 * dot(v, w)
    return (d - 2.0 * v[0] * w[0], d - 2.0 * v[1] * w[1], d - 2.0 * v[2] * w[2],
            -(v[0] * w[1] + w[0] * v[1]), -(v[0] * w[2] + w[0] * v[2]),
            -(v[1] * w[2] + w[1] * v[2]))


def inverse(matrix):
    """Inverse of a small symmetric positive definite matrix (list of rows; Gauss–Jordan,
    no pivoting needed)."""
    n = len(matrix)
    if n == 2:  # the common case (two wings), in closed form
        (p, q), (_, r) = matrix
        d = 1.0 / (p * r - q * q)
        return [[r * d, -q * d], [-q * d, p * d]]
    a = [list(row) + [float(i == j) for j in range(n)] for i, row in enumerate(matrix)]
    for i in range(n):
        p = 1.0 / a[i][i]
        a[i] = [v * p for v in a[i]]
        for k in range(n):
            if k != i and a[k][i] != 0.0:
                f = a[k][i]
                a[k] = [u - f * v for u, v in zip(a[k], a[i])]
    return [row[n:] for row in a]


class HingedPanels(StatePart):
    """The hinged panels of a stack. States: every angle θ (rad), then every rate θ̇ (rad/s),
    in panel order; names '<body>.<panel>'."""

    name = 'panels'

    def __init__(self, panels, inertias, names):
        """panels: scenario Panels with a hinge; inertias: each one's central inertia at
        θ = 0 (3×3, stack axes); names: one per panel."""
        self.panels = tuple(panels)
        self.names = tuple(names)
        self.n = len(self.panels)
        self.state_size = 2 * self.n
        self._axis = tuple(tuple(p.hinge.axis) for p in self.panels)
        self._root = tuple(tuple(p.hinge.root) for p in self.panels)
        self._arm0 = tuple(sub(tuple(p.position), h) for p, h in zip(self.panels, self._root))
        self._j0 = tuple(sym6(j) for j in inertias)
        self._mass = tuple(float(p.mass) for p in self.panels)
        self._stiff = tuple(p.hinge.stiffness for p in self.panels)
        self._damp = tuple(p.hinge.damping for p in self.panels)
        # the hub holds each panel at θ = 0: its point-mass term about the stack origin
        self._at_rest = tuple(_lin6((1.0, j), (m, _point(p.position)))
                              for j, m, p in zip(self._j0, self._mass, self.panels))

    def initial_state(self):
        return (tuple(p.hinge.angle0 for p in self.panels)
                + tuple(p.hinge.rate0 for p in self.panels))

    def adjust(self, inst, y):
        """Each panel moved from θ = 0 to θ: the COM, I_C about it, ċ, the known c̈ and
        İ_C = İ_hub + Σ [θ̇ (e×J − J e×) + m Ṡ(p)] + M [Ṡ(c_hub) − Ṡ(c)] (M constant).
        Written out in floats, as slosh's: this runs at every integrator stage."""
        big_m, inv, n = inst.mass, 1.0 / inst.mass, self.n
        dx = dy = dz = vx = vy = vz = ax = ay = az = 0.0  # M × the COM's shift, rate, c̈
        i0, i1, i2, i3, i4, i5 = inst.inertia
        hub_d = inst.inertia_rate
        d0, d1, d2, d3, d4, d5 = hub_d
        moved = []
        for i in range(n):
            m, (ex, ey, ez), (hx, hy, hz) = self._mass[i], self._axis[i], self._root[i]
            w = y[n + i]
            rows = rotation_rows(self._axis[i], y[i])
            rx, ry, rz = _apply(rows, self._arm0[i])
            px, py, pz = hx + rx, hy + ry, hz + rz
            ux, uy, uz = ey * rz - ez * ry, ez * rx - ex * rz, ex * ry - ey * rx  # e × r
            tx, ty, tz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux  # e × (e × r)
            p0 = self.panels[i].position
            mw = m * w
            dx, dy, dz = dx + m * (px - p0[0]), dy + m * (py - p0[1]), dz + m * (pz - p0[2])
            vx, vy, vz = vx + mw * ux, vy + mw * uy, vz + mw * uz
            ax, ay, az = ax + mw * w * tx, ay + mw * w * ty, az + mw * w * tz
            j = _turn(rows, self._j0[i])
            jxx, jyy, jzz, jxy, jxz, jyz = j
            a = self._at_rest[i]
            # + J + m S(p) − the panel at rest
            i0 += jxx + m * (py * py + pz * pz) - a[0]
            i1 += jyy + m * (px * px + pz * pz) - a[1]
            i2 += jzz + m * (px * px + py * py) - a[2]
            i3 += jxy - m * px * py - a[3]
            i4 += jxz - m * px * pz - a[4]
            i5 += jyz - m * py * pz - a[5]
            # + θ̇ (e×J − J e×) + m Ṡ(p), ṗ = θ̇ e × r
            d0 += 2.0 * (w * (ey * jxz - ez * jxy) + mw * (py * uy + pz * uz))
            d1 += 2.0 * (w * (ez * jxy - ex * jyz) + mw * (px * ux + pz * uz))
            d2 += 2.0 * (w * (ex * jyz - ey * jxz) + mw * (px * ux + py * uy))
            d3 += w * (ez * (jxx - jyy) + ey * jyz - ex * jxz) - mw * (px * uy + ux * py)
            d4 += w * (ey * (jzz - jxx) - ez * jyz + ex * jxy) - mw * (px * uz + ux * pz)
            d5 += w * (ex * (jyy - jzz) + ez * jxz - ey * jxy) - mw * (py * uz + uy * pz)
            moved.append((m, (rx, ry, rz), (ux, uy, uz), (tx, ty, tz), j, w))
        c_hub, c_hub_rate = inst.com, inst.com_rate
        c = (c_hub[0] + inv * dx, c_hub[1] + inv * dy, c_hub[2] + inv * dz)
        c_rate = (c_hub_rate[0] + inv * vx, c_hub_rate[1] + inv * vy, c_hub_rate[2] + inv * vz)
        inst.inertia = _lin6((1.0, (i0, i1, i2, i3, i4, i5)), (big_m, _point(c_hub)),
                             (-big_m, _point(c)))
        inst.inertia_rate = _lin6((1.0, (d0, d1, d2, d3, d4, d5)),
                                  (big_m, _point_rate(c_hub, c_hub_rate)),
                                  (-big_m, _point_rate(c, c_rate)))
        # the flow's İ is this at θ̇ = 0: İ_hub + M [Ṡ(c_hub, ċ_hub) − Ṡ(c, ċ_hub)]; the rest
        # is the panels' swing (Ṡ is linear in the rate)
        hub_rate = inst.motion_rate
        swing = _lin6((1.0, (d0 - hub_d[0], d1 - hub_d[1], d2 - hub_d[2], d3 - hub_d[3],
                             d4 - hub_d[4], d5 - hub_d[5])),
                      (-big_m, _point_rate(c, (inv * vx, inv * vy, inv * vz))))
        inst.motion_rate = _lin6((1.0, hub_rate), (1.0, swing))
        ca = inst.com_accel
        inst.com, inst.com_rate = c, c_rate
        inst.com_accel = (ca[0] + inv * ax, ca[1] + inv * ay, ca[2] + inv * az)
        self._cache = [self._coupled(mv, h, e, c)
                       for mv, h, e in zip(moved, self._root, self._axis)]
        self._big_m = big_m

    @staticmethod
    def _coupled(moved, root, e, com):
        """(m, e, r, e×r, e×(e×r), J, θ̇, I_O, G, s) of one panel once the COM is known."""
        m, r, u, t, j, w = moved
        s = sub(root, com)
        i_o = _lin6((1.0, j), (m, _point(r)))
        g = add(sym_times(i_o, e), scale(m, cross(s, u)))
        return m, e, r, u, t, j, w, i_o, g, s

    def _mass_matrix(self):
        """B (rows): the panels' own rows in θ̈."""
        big_m = self._big_m
        return [[(dot(ci[1], sym_times(ci[7], ci[1])) if a == b else 0.0)
                 - ci[0] * cj[0] * dot(ci[3], cj[3]) / big_m
                 for b, cj in enumerate(self._cache)] for a, ci in enumerate(self._cache)]

    def terms(self, inst, y):
        wx, wy, wz = inst.omega
        crx, cry, crz = inst.com_rate
        ca, cm, acc = inst.com_accel, inst.com_accel_m, inst.accel
        f0, fm = [], []
        hx = hy = hz = gx = gy = gz = 0.0
        for i, (m, e, r, u, t, j, w, i_o, g, s) in enumerate(self._cache):
            ex, ey, ez = e
            ux, uy, uz = u
            sx, sy, sz = s
            ox, oy, oz = wx + w * ex, wy + w * ey, wz + w * ez  # Ω
            lx, ly, lz = sym_times(i_o, (ox, oy, oz))  # I_O Ω
            qx, qy, qz = sym_times(i_o, (ey * oz - ez * oy, ez * ox - ex * oz, ex * oy - ey * ox))
            # e·[θ̇ (e × I_OΩ − I_O (e×Ω)) + ω × I_OΩ]; e·(e × L) = 0
            moment = (-w * (ex * qx + ey * qy + ez * qz)
                      + ex * (wy * lz - wz * ly) + ey * (wz * lx - wx * lz)
                      + ez * (wx * ly - wy * lx))
            # a_O⁰ = a_C + ω × (ω × s) − 2 ω × ċ − c̈ (known part)
            bx, by, bz = wy * sz - wz * sy, wz * sx - wx * sz, wx * sy - wy * sx
            a0x = acc[0] + wy * bz - wz * by - 2.0 * (wy * crz - wz * cry) - ca[0]
            a0y = acc[1] + wz * bx - wx * bz - 2.0 * (wz * crx - wx * crz) - ca[1]
            a0z = acc[2] + wx * by - wy * bx - 2.0 * (wx * cry - wy * crx) - ca[2]
            f0.append(-self._stiff[i] * y[i] - self._damp[i] * w - moment
                      - m * (ux * a0x + uy * a0y + uz * a0z))
            fm.append(m * (ux * cm[0] + uy * cm[1] + uz * cm[2]))
            hx, hy, hz = hx + w * g[0], hy + w * g[1], hz + w * g[2]
            # ḣ⁰ = θ̇² [e × J e + m ρ × (e × (e × r))] − m θ̇ ċ × (e × r), ρ = s + r
            jx, jy, jz = sym_times(j, e)
            px, py, pz = sx + r[0], sy + r[1], sz + r[2]
            tx, ty, tz = t
            ww, mw = w * w, m * w
            gx += (ww * (ey * jz - ez * jy + m * (py * tz - pz * ty))
                   - mw * (cry * uz - crz * uy))
            gy += (ww * (ez * jx - ex * jz + m * (pz * tx - px * tz))
                   - mw * (crz * ux - crx * uz))
            gz += (ww * (ex * jy - ey * jx + m * (px * ty - py * tx))
                   - mw * (crx * uy - cry * ux))
        b_inv = inverse(self._mass_matrix())
        gs = [ci[8] for ci in self._cache]
        # G B⁻¹ Gᵀ, G B⁻¹ f and G B⁻¹ f_m: column a of G B⁻¹ is Σ_b G_b (B⁻¹)_ba
        s0 = s1 = s2 = s3 = s4 = s5 = 0.0
        t0 = t1 = t2 = m0 = m1 = m2 = 0.0
        for a, (g0, g1, g2) in enumerate(gs):
            c0 = c1 = c2 = 0.0
            for b, gb in enumerate(gs):
                k = b_inv[b][a]
                c0, c1, c2 = c0 + gb[0] * k, c1 + gb[1] * k, c2 + gb[2] * k
            s0, s1, s2 = s0 + c0 * g0, s1 + c1 * g1, s2 + c2 * g2
            s3, s4, s5 = s3 + c0 * g1, s4 + c0 * g2, s5 + c1 * g2
            t0, t1, t2 = t0 + c0 * f0[a], t1 + c1 * f0[a], t2 + c2 * f0[a]
            m0, m1, m2 = m0 + c0 * fm[a], m1 + c1 * fm[a], m2 + c2 * fm[a]
        self._back = (b_inv, gs, f0, fm)
        return Terms(h=(hx, hy, hz), hdot0=(gx, gy, gz), inertia_shift=(s0, s1, s2, s3, s4, s5),
                     torque_shift=(t0, t1, t2), torque_shift_m=(m0, m1, m2),
                     back=self._back_substitute)

    def _back_substitute(self, w_dot, scale_m, impulse=False):
        """θ̈ = B⁻¹ (f − Gᵀ ω̇) for the ω̇ just solved (or the jumps of an impulse)."""
        b_inv, gs, f0, fm = self._back
        rhs = [(0.0 if impulse else a) + scale_m * b - dot(g, w_dot)
               for a, b, g in zip(f0, fm, gs)]
        return [sum(row[k] * rhs[k] for k in range(self.n)) for row in b_inv]

    def momentum(self, inst, y):
        """Σ G_i θ̇_i (N·m·s, stack axes), after adjust."""
        h = ZERO
        for ci in self._cache:
            h = add(h, scale(ci[6], ci[8]))
        return h

    def derivative(self, y, accelerations):
        return tuple(y[self.n:]) + tuple(accelerations)

    def jumped(self, y, jumps):
        return tuple(y[:self.n]) + tuple(a + b for a, b in zip(y[self.n:], jumps))

    def com_accel(self, inst, y, ydot):
        """Σ m (e×r) θ̈ / M: the share of c̈ the panels' angular accelerations make."""
        out = ZERO
        for ci, a in zip(self._cache, ydot[self.n:]):
            out = add(out, scale(ci[0] * a / self._big_m, ci[3]))
        return out

    def energy(self, inst, y):
        """(ω·Σ G θ̇ + ½ θ̇ᵀ B θ̇, ½ Σ k θ²): exact at ṁ = 0."""
        rates = y[self.n:]
        b = self._mass_matrix()
        own = 0.5 * sum(rates[a] * b[a][k] * rates[k] for a in range(self.n)
                        for k in range(self.n))
        spring = sum(0.5 * k * a * a for k, a in zip(self._stiff, y[:self.n]))
        return dot(inst.omega, self.momentum(inst, y)) + own, spring

    def modes(self, inst):
        """Per panel (Hz, damping ratio) on the free stack, the other panels held, after
        adjust: k and c against the panel's inertia with the hub free to turn and recoil,
        B_ii − G_iᵀ I_C⁻¹ G_i (held base: eᵀ I_O e, which can be far lower)."""
        inverse_c = inverse6(inst.inertia)
        b = self._mass_matrix()
        out = []
        for i, ci in enumerate(self._cache):
            g = ci[8]
            free = b[i][i] - dot(g, sym_times(inverse_c, g))
            k, c = self._stiff[i], self._damp[i]
            out.append((math.sqrt(k / free) / (2.0 * math.pi), c / (2.0 * math.sqrt(k * free))))
        return out

    def torques(self, y):
        """The spring and damper's torque on each panel about its hinge (N·m)."""
        n = self.n
        return tuple(-k * a - c * r for k, c, a, r in zip(self._stiff, self._damp, y[:n], y[n:]))

    def outputs(self, inst, y):
        return {'panel_angle': tuple(y[:self.n]), 'panel_rate': tuple(y[self.n:]),
                'panel_torque': self.torques(y), 'panel_names': self.names}

    def labels(self):
        return (tuple(f'panel {n} angle' for n in self.names)
                + tuple(f'panel {n} rate' for n in self.names))

    def problem(self, y):
        """Why a panel has left its model: turned past a right angle, into its body."""
        for name, angle in zip(self.names, y[:self.n]):
            if not abs(angle) <= HINGE_LIMIT:
                return (f'hinged panel {name!r} turned {angle:.4g} rad, past ±π/2 about its '
                        'hinge: it would fold into its body (a spring too soft for the rates, '
                        'or a fixed step too long for its frequency)')
        return None

    def turned(self, y):
        """{plate owner '<body>.<panel>': (R rows, hinge root)}: where each panel's plates are
        now, for drag, SRP and plume impingement."""
        return {name: (rotation_rows(e, a), h) for name, e, h, a in zip(
            self.names, self._axis, self._root, y[:self.n])}


HINGE_LIMIT = math.pi / 2
