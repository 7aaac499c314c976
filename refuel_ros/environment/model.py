"""The disturbance environment of one scenario: which sources are on and their inputs.

``Environment.evaluate`` returns every enabled source's force and torque in stack axes, the
torques about the instantaneous COM (the lever arms move with the propellant, PHYSICS.md
§1.10). Sources: gravity_gradient, drag, srp, plume, magnetic.

The same code evaluates one run (floats) or a batch of runs at once (``Environment.stacked``:
each number an (N,) array, dynamics/generic.py), so a batch cannot drift from its runs.
"""
import dataclasses

import numpy as np

from .atmosphere import density
from .drag import drag_force_torque
from .facets import FacetTable, body_facets, turned_facets
from .gravity_gradient import gravity_gradient_torque
from .orbit import MU_EARTH, OMEGA_EARTH, R_EARTH
from .magnetic import dipole_axis_eci, dipole_field, magnetic_torque
from .plume import impingement_force_torque, plume_force_torque
from .srp import srp_force_torque
from .sun import (
    AU, SOLAR_PRESSURE_1AU, cone_angles, cylinder_boundary, in_shadow, julian_date,
    sun_position, sunlit_fraction)
from ..dynamics.generic import maximum, minimum, sqrt, where
from ..dynamics.vec import ZERO, add

SOURCES = ('gravity_gradient', 'drag', 'srp', 'plume', 'magnetic')


def drag_coefficient(cd, model, altitude):
    """C_D: constant, or [P] PHYSICS.md §3.2's rise of +0.4 from 300 km to 600 km."""
    if model == 'altitude':
        return cd + 0.4 * minimum(1.0, maximum(0.0, (altitude - 300e3) / 300e3))
    return cd


class Environment:
    """Disturbance models for a scenario with an orbit."""

    def __init__(self, scenario):
        env = scenario.environment
        self.sources = env.enabled()
        self.cd = env.drag_cd
        self.cd_model = env.drag_cd_model
        self.facets = body_facets(scenario.bodies)
        self.plates = self.facets  # what drag and SRP sum over: a FacetTable in a batch
        self.epoch_jd = julian_date(scenario.orbit.epoch)
        self.thrusters = scenario.thrusters
        self.shadow = env.shadow
        self.dipole = env.magnetic_dipole

    @classmethod
    def stacked(cls, environments):
        """One Environment for runs whose scenarios differ only in numbers: each number is an
        (N,) array, one element per run; what is not a number (the sources, the shadow and
        drag models, the facets' bodies, the firing windows) must be the same, else
        ValueError says which."""
        first = environments[0]
        out = object.__new__(cls)
        for key, value in vars(first).items():
            if key != 'plates':
                out.__dict__[key] = _stack(key, [vars(e)[key] for e in environments])
        out.plates = FacetTable.of(out.facets)
        return out

    def sun(self, t):
        """Sun position (m, eci) at sim time t (s)."""
        direction, distance = sun_position(self.epoch_jd + t / 86400.0)
        return tuple(distance * AU * c for c in direction)

    def shadow_functions(self):
        """{boundary: g(t, r)}: continuous functions of the COM position r (m, eci), positive
        on the sunlit side, zero on the boundary (for the adaptive run's events; of arrays
        for a stacked Environment, simulation/batched.py)."""
        if self.shadow == 'cylindrical':
            def shadow(t, r):
                sun = self.sun(t)
                d = sqrt(sum(c * c for c in sun))
                return cylinder_boundary(r, tuple(c / d for c in sun))
            return {'shadow': shadow}

        def penumbra(t, r):
            a, b, c = cone_angles(r, self.sun(t))
            return c - (a + b)

        def umbra(t, r):
            a, b, c = cone_angles(r, self.sun(t))
            return c - (b - a)
        return {'penumbra': penumbra, 'umbra': umbra}

    @staticmethod
    def shadow_name(boundary, sunlit_side):
        """'umbra entry', 'penumbra exit', ... for a crossing of boundary."""
        return f'{boundary} {"exit" if sunlit_side else "entry"}'

    def evaluate(self, t, r, v, r_nb, inertia, com, plumes=(), turned=None):
        """({source: force N}, {source: torque N·m}, shadow) in stack axes; shadow is the
        fraction of the Sun hidden by the Earth (0 sunlit, 1 umbra).

        t: sim s; r, v: COM position and velocity (m, m/s, eci); r_nb: rows of R_{eci<-stack};
        inertia: rows of I_C (kg·m², stack axes); com: m in stack coordinates; plumes: RCS
        thrusters firing now, whose plumes impinge on the other bodies (with ``plume``);
        turned: {plate owner: (R rows, pivot)} of the plates that moved (hinged panels).
        """
        forces, torques = {}, {}
        facets, plates = self.facets, self.plates
        if turned:
            facets = plates = turned_facets(self.facets, turned)
        shadow = 0.0
        if 'gravity_gradient' in self.sources:
            forces['gravity_gradient'] = ZERO
            torques['gravity_gradient'] = gravity_gradient_torque(MU_EARTH, _to_body(r_nb, r),
                                                                  inertia)
        if 'drag' in self.sources:
            altitude = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) - R_EARTH
            wind = (v[0] + OMEGA_EARTH * r[1], v[1] - OMEGA_EARTH * r[0], v[2])  # v − ω_E × r
            forces['drag'], torques['drag'] = drag_force_torque(
                density(altitude), _to_body(r_nb, wind), plates, com,
                drag_coefficient(self.cd, self.cd_model, altitude))
        if 'srp' in self.sources:
            sun, distance = sun_position(self.epoch_jd + t / 86400.0)
            to_sun = tuple(distance * AU * s - p for s, p in zip(sun, r))
            if self.shadow == 'cylindrical':
                lit = where(in_shadow(r, sun), 0.0, 1.0)
            else:
                lit = sunlit_fraction(r, tuple(distance * AU * s for s in sun))
            shadow = 1.0 - lit
            length = sqrt(sum(c * c for c in to_sun))
            ratio = AU / length
            pressure = lit * SOLAR_PRESSURE_1AU * (ratio * ratio)
            forces['srp'], torques['srp'] = srp_force_torque(
                pressure, _to_body(r_nb, tuple(c / length for c in to_sun)), plates, com)
        if 'plume' in self.sources:
            forces['plume'], torques['plume'] = plume_force_torque(t, self.thrusters,
                                                                   facets, com)
            if plumes:
                f, tau = impingement_force_torque(plumes, facets, com)
                forces['plume'], torques['plume'] = add(forces['plume'], f), add(
                    torques['plume'], tau)
        if 'magnetic' in self.sources:
            field = dipole_field(r, dipole_axis_eci(self.epoch_jd + t / 86400.0))
            forces['magnetic'] = ZERO
            torques['magnetic'] = magnetic_torque(self.dipole, _to_body(r_nb, field))
        return forces, torques, shadow


def _stack(key, values):
    """values (one per run) as one: numbers as an (N,) array, tuples and records by field;
    anything else must be equal in every run."""
    first = values[0]
    if isinstance(first, (float, int)) and not isinstance(first, bool):
        return np.array(values, dtype=float)
    if dataclasses.is_dataclass(first):
        if len({type(v) for v in values}) != 1:
            raise ValueError(f'{key} differs between the runs')
        return dataclasses.replace(first, **{
            f.name: _stack(f.name, [getattr(v, f.name) for v in values])
            for f in dataclasses.fields(first)})
    if isinstance(first, tuple) and key != 'schedule':
        if len({len(v) for v in values}) != 1:
            raise ValueError(f'{key}: the runs have different numbers of them')
        return tuple(_stack(key, list(column)) for column in zip(*values))
    if any(v != first for v in values[1:]):
        raise ValueError(f'{key} differs between the runs')
    return first


def _to_body(r_nb, vector):
    """R_NBᵀ v: eci components -> stack components."""
    return tuple(r_nb[0][i] * vector[0] + r_nb[1][i] * vector[1] + r_nb[2][i] * vector[2]
                 for i in range(3))
