"""RCS thrusters that burn propellant: the stack as an open system (docs/physics.md § Open
system).

Thruster j at nozzle p_j, exhaust direction d_j, thrust T_j and specific impulse Isp_j draws
ṁ_j = T_j / (Isp_j g₀) from tank k(j) while it fires. With the propellant's flow from the tank
centroid r_k to the nozzle along a straight feed line (its momentum counted, as the transfer
line's), the momentum of the stack's contents about their COM C obeys, in stack axes,

    d/dt|_B (I_C ω + h) + ω × (I_C ω + h) = τ_ext + Σ ρ_j × F_j − Σ ṁ_j S(ρ_j) ω − ċ × Σ ṁ_j ρ_j

with ρ_j = p_j − c, F_j = −T_j d_j (the thrust), S(ρ) = |ρ|² I − ρ ρᵀ: the thrust's torque
about the moving COM, the jet damping (the momentum the exhaust carries away because the nozzle
turns with the stack), and a term of order ṁ² from the COM's own drift. h includes the feed
lines', Σ ṁ_j (r_k × p_j − c × (p_j − r_k)); I_C, C and İ_C are those of what is left in the
stack (``adjust``). Every term is frame-free (the absolute velocity of the stack cancels, which
is what the feed lines' momentum is needed for).

States: the propellant burned from each feeding tank (kg). The Simulator switches thrusters on
and off between integrator pieces; a switch steps ṁ_j and so h, and is applied as the impulse
that keeps the momentum continuous (``feed_momentum``).
"""
from ..dynamics.parts import StatePart, Terms
from ..dynamics.vec import ZERO, add, cross, scale, sub

G0 = 9.80665  # m/s², standard gravity (Isp in seconds)


def mass_flow(thrust, isp):
    """ṁ (kg/s) of a thruster of thrust (N) and specific impulse (s)."""
    return thrust / (isp * G0)


def step_problem(thrusters, step_s):
    """A warning when a thruster can never fire at a command step of step_s (s): an on-time
    is cut to the step, and one shorter than min_on_s is not fired (commands.py); or None."""
    short = [t.name for t in thrusters if step_s < t.min_on_s]
    if not short:
        return None
    longest = max(t.min_on_s for t in thrusters)
    return (f'thrusters {", ".join(short)} can never fire: their min_on_s (up to {longest:g} s) '
            f'is longer than the step of {step_s:g} s that cuts every on-time')


def point_inertia(r):
    """S(r) = |r|² I − r rᵀ as a 6-tuple (xx, yy, zz, xy, xz, yz)."""
    x, y, z = r
    return (y * y + z * z, x * x + z * z, x * x + y * y, -x * y, -x * z, -y * z)


def _axpy6(a, k, b):
    return tuple(p + k * q for p, q in zip(a, b))


class Thrusters(StatePart):
    """The scenario's RCS thrusters (scenario.RcsThruster), with what the Simulator tells them
    of the transfer (donor and receiver indices) and the mass model (tank centroids and unit
    inertias, stack)."""

    name = 'rcs'

    def __init__(self, specs, tank_names, tank_position, tank_unit_inertia, flowing):
        from ..dynamics.eom import sym6
        self.specs = tuple(specs)
        self.tank_names = tuple(tank_names)
        self.names = tuple(s.name for s in self.specs)
        tanks = sorted({tank_names.index(s.tank) for s in self.specs})
        self.tanks = tuple(tanks)  # feeding tank indices, the order of the states
        self.state_size = len(tanks)
        self.tank_of = tuple(tanks.index(tank_names.index(s.tank)) for s in self.specs)
        self.mdot = tuple(mass_flow(s.thrust, s.isp) for s in self.specs)
        pos = [tuple(float(c) for c in tank_position[k]) for k in range(len(tank_names))]
        unit = [sym6(tank_unit_inertia[k]) for k in range(len(tank_names))]
        self._tank = tuple((pos[k], unit[k]) for k in tanks)
        self._flowing = tuple((pos[k], unit[k]) for k in flowing)  # donor, receiver
        self._feed = tuple((cross(pos[tank_names.index(s.tank)], s.position),
                            sub(s.position, pos[tank_names.index(s.tank)])) for s in self.specs)
        self.firing = [False] * len(self.specs)
        self._cache = None

    def tank_flows(self):
        """ṁ (kg/s) drawn from each feeding tank now."""
        out = [0.0] * self.state_size
        for on, k, m in zip(self.firing, self.tank_of, self.mdot):
            if on:
                out[k] += m
        return out

    def adjust(self, inst, y):
        """Take the burned propellant y out of the hub: mass, COM, I_C about the new COM, İ_C
        of every tank whose content changes (the transfer's two and the burning ones), ċ."""
        burned = sum(y)
        if burned == 0.0 and not any(self.firing):
            self._cache = (inst.com, inst.com_rate)
            return
        m0, c0 = inst.mass, inst.com
        mass = m0 - burned
        moment = scale(m0, c0)
        origin = _axpy6(inst.inertia, m0, point_inertia(c0))  # I about the stack origin
        for b, (r, unit) in zip(y, self._tank):
            moment = sub(moment, scale(b, r))
            origin = _axpy6(_axpy6(origin, -b, unit), -b, point_inertia(r))
        com = scale(1.0 / mass, moment)
        inertia = _axpy6(origin, -mass, point_inertia(com))
        rate = (0.0,) * 6
        (r_d, j_d), (r_r, j_r) = self._flowing
        for sign, (r, unit) in ((-1.0, (r_d, j_d)), (1.0, (r_r, j_r))):
            rate = _axpy6(_axpy6(rate, sign * inst.mdot, unit), sign * inst.mdot,
                          point_inertia(sub(r, com)))
        drift = scale(inst.mdot, sub(r_r, r_d))
        for m, (r, unit) in zip(self.tank_flows(), self._tank):
            if m:
                rate = _axpy6(_axpy6(rate, -m, unit), -m, point_inertia(sub(r, com)))
                drift = sub(drift, scale(m, sub(r, com)))
        com_rate = scale(1.0 / mass, drift)
        inst.mass, inst.com, inst.inertia, inst.inertia_rate = mass, com, inertia, rate
        inst.com_rate = com_rate
        inst.com_accel_m = scale(1.0 / mass, sub(r_r, r_d))
        self._cache = (com, com_rate)

    def loads(self, inst):
        """({source: force N}, {source: torque N·m}), stack axes, about the adjusted COM."""
        force, thrust, jet = self.pushes(inst)
        return {'thrusters': force, 'jet_damping': ZERO}, \
            {'thrusters': thrust, 'jet_damping': jet}

    def plumes(self):
        return tuple(s for s, on in zip(self.specs, self.firing) if on)

    def reset(self):
        self.firing = [False] * len(self.specs)

    def mode(self):
        return tuple(self.firing)

    def set_mode(self, mode):
        self.firing = list(mode)

    def drawn(self, y):
        return tuple(zip(self.tanks, y))

    def labels(self):
        return tuple(f'burned {self.tank_names[k]}' for k in self.tanks)

    def pushes(self, inst):
        """(force N, thrust torque N·m, jet torque N·m), stack axes, about the adjusted COM."""
        com, com_rate = self._cache
        force = torque = jet = flux = ZERO
        w = inst.omega
        for on, spec, m in zip(self.firing, self.specs, self.mdot):
            if not on:
                continue
            rho = sub(spec.position, com)
            push = scale(-spec.thrust, spec.direction)
            force = add(force, push)
            torque = add(torque, cross(rho, push))
            # −ṁ S(ρ) ω = −ṁ (|ρ|² ω − ρ (ρ·ω)) = −ṁ ρ × (ω × ρ)
            jet = sub(jet, scale(m, cross(rho, cross(w, rho))))
            flux = add(flux, scale(m, rho))
        return force, torque, sub(jet, cross(com_rate, flux))

    def feed_momentum(self, com, j):
        """h of thruster j's feed line while it fires (N·m·s, stack axes), COM com."""
        area, span = self._feed[j]
        return scale(self.mdot[j], sub(area, cross(com, span)))

    def momentum(self, inst, y):
        com = self._cache[0]
        h = ZERO
        for j, on in enumerate(self.firing):
            if on:
                h = add(h, self.feed_momentum(com, j))
        return h

    def terms(self, inst, y):
        """The feed lines' h and ḣ = −Σ ṁ_j ċ × (p_j − r_k) (ṁ_j constant while firing)."""
        com, com_rate = self._cache
        h = rate = ZERO
        for j, on in enumerate(self.firing):
            if on:
                h = add(h, self.feed_momentum(com, j))
                rate = sub(rate, scale(self.mdot[j], cross(com_rate, self._feed[j][1])))
        return Terms(h=h, hdot0=rate)

    def derivative(self, y, accelerations):
        return tuple(self.tank_flows())
