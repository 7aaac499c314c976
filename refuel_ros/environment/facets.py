"""Flat-plate surface model of the dry bodies, for drag, SRP and plume impingement.

A facet is a flat plate fixed in the ``stack`` frame: area (m²), outward unit normal, centroid
(m, stack coordinates), the name of its body and optical fractions (specular, diffuse; the rest
is absorbed). Boxes give 6 faces; cylinders ``CYLINDER_SIDES`` side plates plus two end caps;
point bodies none; a body's ``orientation`` turns its faces, and each panel adds a front and a
back plate. Faces pressed together at the docking interface (opposite normals, same
centroid) lose the overlapping area: min(A1, A2) from each, which is exact for the coaxial
stacks of the mission cases. Other self-shadowing is not modelled (PHYSICS.md §3.2).
"""
import math
from dataclasses import dataclass

import numpy as np

CYLINDER_SIDES = 12


@dataclass(frozen=True)
class Facet:
    area: float
    normal: tuple
    centroid: tuple
    body: str
    specular: float
    diffuse: float


@dataclass(frozen=True)
class FacetTable:
    """The facets of a batch of runs, facet-major: each field an (F, N) array (or (F, 1) where
    every run has the same), so that drag and SRP take one array operation for all facets
    of all runs where the single run loops over its facets. Sums over facets are reductions
    over the first axis, in facet order: the single run's loop, term by term."""

    area: np.ndarray
    normal: tuple
    centroid: tuple
    specular: np.ndarray
    diffuse: np.ndarray

    @classmethod
    def of(cls, facets):
        """From Facets whose numbers are floats or (N,) arrays (Environment.stacked's)."""
        def column(values):
            return np.array(np.broadcast_arrays(*values), dtype=float) if any(
                np.ndim(v) for v in values) else np.array(values, dtype=float)[:, None]
        return cls(column([f.area for f in facets]),
                   tuple(column([f.normal[i] for f in facets]) for i in range(3)),
                   tuple(column([f.centroid[i] for f in facets]) for i in range(3)),
                   column([f.specular for f in facets]), column([f.diffuse for f in facets]))


def facet_sum(x):
    """Σ over facets of an (F, N) array, in facet order (the single run's loop). numpy
    reduces the first axis term by term, but an (F, 1) array is one contiguous row to it,
    summed pairwise: a batch of one run adds its facets one by one instead."""
    x = np.asarray(x)
    if x.shape[1] > 1:
        return np.add.reduce(x, axis=0)
    total = x[0]
    for row in x[1:]:
        total = total + row
    return total


def _box_faces(size, center):
    out = []
    for axis in range(3):
        others = [size[i] for i in range(3) if i != axis]
        for sign in (1.0, -1.0):
            normal = tuple(sign if i == axis else 0.0 for i in range(3))
            centroid = tuple(center[i] + (0.5 * sign * size[i] if i == axis else 0.0)
                             for i in range(3))
            out.append((others[0] * others[1], normal, centroid))
    return out


def _cylinder_faces(radius, length, axis, center):
    u, w = [i for i in range(3) if i != axis]
    out = []
    for sign in (1.0, -1.0):
        normal = tuple(sign if i == axis else 0.0 for i in range(3))
        centroid = tuple(center[i] + (0.5 * sign * length if i == axis else 0.0)
                         for i in range(3))
        out.append((math.pi * radius ** 2, normal, centroid))
    # Prism of CYLINDER_SIDES plates with the cylinder's lateral area.
    width = 2.0 * math.pi * radius / CYLINDER_SIDES
    for k in range(CYLINDER_SIDES):
        angle = 2.0 * math.pi * (k + 0.5) / CYLINDER_SIDES
        normal = [0.0, 0.0, 0.0]
        normal[u], normal[w] = math.cos(angle), math.sin(angle)
        centroid = list(center)
        centroid[u] += radius * math.cos(angle)
        centroid[w] += radius * math.sin(angle)
        out.append((width * length, tuple(normal), tuple(centroid)))
    return out


def _rotated(faces, orientation, center):
    """Faces of a shape turned by orientation (rows, shape -> stack) about its centre."""
    if orientation is None:
        return faces

    def turn(v):
        return tuple(sum(orientation[i][j] * v[j] for j in range(3)) for i in range(3))
    return [(area, turn(normal), tuple(c + d for c, d in zip(center, turn(
        tuple(p - q for p, q in zip(centroid, center))))))
        for area, normal, centroid in faces]


def panel_faces(panel):
    """Front and back plates of a flat panel."""
    a, b = panel.size
    back = tuple(-c for c in panel.normal)
    return [(a * b, panel.normal, panel.position), (a * b, back, panel.position)]


def body_facets(bodies):
    """Facets of every body and panel (tuple of Facet), docking-interface contact removed."""
    plates = []
    for body in bodies:
        shape = body.shape
        if shape.kind == 'box':
            faces = _box_faces(shape.size, body.position)
        elif shape.kind == 'cylinder':
            faces = _cylinder_faces(shape.radius, shape.length, shape.axis, body.position)
        else:
            faces = []
        faces = _rotated(faces, body.orientation, body.position)
        plates += [[area, normal, centroid, body.name, body.specular, body.diffuse]
                   for area, normal, centroid in faces]
        for panel in body.panels:
            plates += [[area, normal, centroid, f'{body.name}.{panel.name}', panel.specular,
                        panel.diffuse] for area, normal, centroid in panel_faces(panel)]
    _remove_contact(plates)
    return tuple(Facet(*p) for p in plates if p[0] > 1e-12)


def turned_facets(facets, turned):
    """facets with the plates of each owner in turned ({owner: (R rows, pivot)}) turned by R
    about pivot (m, stack): a hinged panel's plates where the panel is now."""
    out = []
    for f in facets:
        move = turned.get(f.body)
        if move is None:
            out.append(f)
            continue
        (a, b, c), pivot = move
        n, (px, py, pz) = f.normal, pivot
        x, y, z = f.centroid[0] - px, f.centroid[1] - py, f.centroid[2] - pz
        out.append(Facet(f.area, (a[0] * n[0] + a[1] * n[1] + a[2] * n[2],
                                  b[0] * n[0] + b[1] * n[1] + b[2] * n[2],
                                  c[0] * n[0] + c[1] * n[1] + c[2] * n[2]),
                         (px + a[0] * x + a[1] * y + a[2] * z, py + b[0] * x + b[1] * y + b[2] * z,
                          pz + c[0] * x + c[1] * y + c[2] * z), f.body, f.specular, f.diffuse))
    return tuple(out)


def _remove_contact(plates):
    for i, a in enumerate(plates):
        for b in plates[i + 1:]:
            touching = a[3] != b[3] and all(abs(p - q) < 1e-9 for p, q in zip(a[2], b[2]))
            opposite = sum(p * q for p, q in zip(a[1], b[1])) < -1.0 + 1e-9
            if touching and opposite:
                overlap = min(a[0], b[0])
                a[0] -= overlap
                b[0] -= overlap
