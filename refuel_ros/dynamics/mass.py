"""Mass properties of the docked stack: parts, centre of mass, inertia about the moving COM.

Frame: every position and tensor here is in the structure-fixed ``stack`` frame (origin at the
docking interface, x from the donor toward the receiver), metres and kg·m².

The stack is a closed system (PHYSICS.md §1.1): propellant only moves between tanks, so the
total mass is constant and the inertia rate about the moving COM is the exact identity
``İ_C = Σ_k [J̇_k + ṁ_k S(q_k)]`` (PHYSICS.md §1.4, Eq. 1), never a finite difference.
"""
from dataclasses import dataclass

import numpy as np

_E = np.eye(3)


def parallel_axis(q):
    """Parallel-axis operator S(q) = |q|² E − q qᵀ (m²) for an offset q (3,) in metres."""
    q = np.asarray(q, dtype=float)
    return np.dot(q, q) * _E - np.outer(q, q)


def box_inertia(mass, size):
    """Central inertia (kg·m²) of a uniform solid box of edge lengths size = (a, b, c) m."""
    a, b, c = size
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def cylinder_inertia(mass, radius, length, axis):
    """Central inertia (kg·m²) of a uniform solid cylinder with its axis along stack axis 0/1/2.

    J_axial = m R²/2, J_transverse = m (3R² + L²)/12 (PHYSICS.md §1.3).
    """
    j = np.full(3, mass * (3.0 * radius ** 2 + length ** 2) / 12.0)
    j[axis] = 0.5 * mass * radius ** 2
    return np.diag(j)


def sphere_inertia(mass, radius):
    """Central inertia (kg·m²) of a uniform solid sphere: 2/5 m r² E."""
    return 0.4 * mass * radius ** 2 * _E


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), COM (3,) m in stack coordinates, inertia (3, 3) kg·m² about the COM."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def combine(masses, positions, inertias):
    """Mass properties of parts with masses (n,), centroids (n, 3) and central inertias (n, 3, 3).

    I_C = Σ_k [J_k + m_k S(p_k − r_C)]   (PHYSICS.md §1.3)
    """
    masses = np.asarray(masses, dtype=float)
    positions = np.asarray(positions, dtype=float)
    total = masses.sum()
    com = masses @ positions / total
    inertia = np.asarray(inertias, dtype=float).sum(axis=0)
    for m, p in zip(masses, positions):
        inertia = inertia + m * parallel_axis(p - com)
    return MassProperties(total, com, inertia)


def inertia_rate(mass_rates, positions, inertia_rates, com):
    """İ_C (kg·m²/s) about the moving COM, Eq. (1) of PHYSICS.md §1.4.

    mass_rates (n,) kg/s, centroids (n, 3) fixed in the structure, J̇_k (n, 3, 3), com (3,).
    The COM drift terms cancel because Σ m_k q_k = 0, so only ṁ_k and J̇_k appear.
    """
    rate = np.asarray(inertia_rates, dtype=float).sum(axis=0)
    for mdot, p in zip(mass_rates, np.asarray(positions, dtype=float)):
        rate = rate + mdot * parallel_axis(p - com)
    return rate


@dataclass(frozen=True)
class MassModel:
    """Rigid dry parts plus propellant tanks whose central inertia is proportional to their fill.

    Every tank model offered (point, constant-volume sphere, uniform fill of the host body) has a
    fixed centroid and J_k = m_k · Ĵ_k, with Ĵ_k the inertia per kilogram (m²).

    Arrays: dry_mass (nb,), dry_position (nb, 3), dry_inertia (nb, 3, 3);
    tank_position (nt, 3), tank_unit_inertia (nt, 3, 3).
    """

    dry_mass: np.ndarray
    dry_position: np.ndarray
    dry_inertia: np.ndarray
    tank_position: np.ndarray
    tank_unit_inertia: np.ndarray

    def properties(self, fuel):
        """Mass properties for propellant masses fuel (nt,) kg."""
        fuel = np.asarray(fuel, dtype=float)
        return combine(
            np.concatenate([self.dry_mass, fuel]),
            np.concatenate([self.dry_position, self.tank_position]),
            np.concatenate([self.dry_inertia, fuel[:, None, None] * self.tank_unit_inertia]))

    def inertia_rate(self, fuel, fuel_rate):
        """İ_C (kg·m²/s) for propellant masses fuel (nt,) kg changing at fuel_rate (nt,) kg/s."""
        fuel_rate = np.asarray(fuel_rate, dtype=float)
        com = self.properties(fuel).com
        return inertia_rate(fuel_rate, self.tank_position,
                            fuel_rate[:, None, None] * self.tank_unit_inertia, com)


@dataclass(frozen=True)
class TransferInertia:
    """Exact inertia about the COM as a quadratic in the transferred mass x (kg).

    For a flow from tank i to tank j, fuel = fuel0 + x (e_j − e_i), and because every tank's
    J_k is linear in its mass, I_C(x) = c0 + x c1 + x² c2 exactly (derivation in docs/physics.md),
    so İ_C = ẋ (c1 + 2 x c2). The integrator uses this form: it costs a few multiplications per
    stage instead of re-summing all parts, and it is tested against MassModel.inertia_rate.
    Coefficients are (3, 3) arrays in kg·m², kg·m²/kg and kg·m²/kg².
    """

    c0: np.ndarray
    c1: np.ndarray
    c2: np.ndarray

    @classmethod
    def from_model(cls, model, fuel0, source, target):
        """Coefficients for moving propellant from tank index source to tank index target."""
        props = model.properties(fuel0)
        total = props.mass
        first_moment = props.mass * props.com
        d = model.tank_position[target] - model.tank_position[source]
        origin_rate = (model.tank_unit_inertia[target] + parallel_axis(model.tank_position[target])
                       - model.tank_unit_inertia[source]
                       - parallel_axis(model.tank_position[source]))
        cross = 2.0 * np.dot(first_moment, d) * _E - np.outer(first_moment, d) \
            - np.outer(d, first_moment)
        return cls(props.inertia.copy(), origin_rate - cross / total, -parallel_axis(d) / total)

    def inertia(self, x):
        """I_C (3, 3) kg·m² after x kg have moved."""
        return self.c0 + x * (self.c1 + x * self.c2)

    def rate(self, x, xdot):
        """İ_C (3, 3) kg·m²/s after x kg have moved, flowing at xdot kg/s."""
        return xdot * (self.c1 + 2.0 * x * self.c2)
