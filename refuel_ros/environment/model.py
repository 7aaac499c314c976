"""The disturbance environment of one scenario: which sources are on and their inputs.

``Environment.evaluate`` returns every enabled source's force and torque in stack axes, the
torques about the instantaneous COM (the lever arms move with the propellant, PHYSICS.md
§1.10). Sources: gravity_gradient, drag, srp, plume.
"""
import math

from .atmosphere import density
from .drag import drag_force_torque
from .facets import body_facets
from .gravity_gradient import gravity_gradient_torque
from .orbit import MU_EARTH, OMEGA_EARTH, R_EARTH
from .plume import plume_force_torque
from .srp import srp_force_torque
from .sun import AU, SOLAR_PRESSURE_1AU, in_shadow, julian_date, sun_position
from .vec import ZERO

SOURCES = ('gravity_gradient', 'drag', 'srp', 'plume')


def drag_coefficient(cd, model, altitude):
    """C_D: constant, or [P] PHYSICS.md §3.2's rise of +0.4 from 300 km to 600 km."""
    if model == 'altitude':
        return cd + 0.4 * min(1.0, max(0.0, (altitude - 300e3) / 300e3))
    return cd


class Environment:
    """Disturbance models for a scenario with an orbit."""

    def __init__(self, scenario):
        env = scenario.environment
        self.sources = env.enabled()
        self.cd = env.drag_cd
        self.cd_model = env.drag_cd_model
        self.facets = body_facets(scenario.bodies)
        self.epoch_jd = julian_date(scenario.orbit.epoch)
        self.thrusters = scenario.thrusters

    def evaluate(self, t, r, v, r_nb, inertia, com):
        """({source: force N}, {source: torque N·m}, in_shadow) in stack axes.

        t: sim s; r, v: COM position and velocity (m, m/s, eci); r_nb: rows of R_{eci<-stack};
        inertia: rows of I_C (kg·m², stack axes); com: m in stack coordinates.
        """
        forces, torques = {}, {}
        shadow = False
        if 'gravity_gradient' in self.sources:
            forces['gravity_gradient'] = ZERO
            torques['gravity_gradient'] = gravity_gradient_torque(MU_EARTH, _to_body(r_nb, r),
                                                                  inertia)
        if 'drag' in self.sources:
            altitude = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2) - R_EARTH
            wind = (v[0] + OMEGA_EARTH * r[1], v[1] - OMEGA_EARTH * r[0], v[2])  # v − ω_E × r
            forces['drag'], torques['drag'] = drag_force_torque(
                density(altitude), _to_body(r_nb, wind), self.facets, com,
                drag_coefficient(self.cd, self.cd_model, altitude))
        if 'srp' in self.sources:
            sun, distance = sun_position(self.epoch_jd + t / 86400.0)
            shadow = in_shadow(r, sun)
            to_sun = tuple(distance * AU * s - p for s, p in zip(sun, r))
            length = math.sqrt(sum(c * c for c in to_sun))
            pressure = 0.0 if shadow else SOLAR_PRESSURE_1AU * (AU / length) ** 2
            forces['srp'], torques['srp'] = srp_force_torque(
                pressure, _to_body(r_nb, tuple(c / length for c in to_sun)), self.facets, com)
        if 'plume' in self.sources:
            forces['plume'], torques['plume'] = plume_force_torque(t, self.thrusters,
                                                                   self.facets, com)
        return forces, torques, shadow


def _to_body(r_nb, vector):
    """R_NBᵀ v: eci components -> stack components."""
    return tuple(r_nb[0][i] * vector[0] + r_nb[1][i] * vector[1] + r_nb[2][i] * vector[2]
                 for i in range(3))
