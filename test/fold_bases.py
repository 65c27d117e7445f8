"""FOLD documents (dicts) of classic one-vertex bases, built from their geometry.

Every builder returns a FOLD 1.1 dictionary of the square sheet ``[-radius, radius]^2``
(in the pattern's own coordinates ``(u, v)``) with one vertex at its centre and straight
spokes from the centre to the border.  Layout:

- vertex 0 is the centre, vertex ``j + 1`` the far end of spoke ``j`` (spokes in increasing
  angle in ``[0, 360)``, counter-clockwise in ``(u, v)``), then the corners no spoke hits;
- edges: the spokes in spoke order, the border (B), then the chords (F) that triangulate
  the faces when asked; ``shuffle_edges`` permutes them and turns some round;
- faces are counter-clockwise in ``(u, v)``;
- the custom key ``test:spokes_deg`` holds the spoke angles (deg, in ``(u, v)``).

Folded states to check an animation against: :func:`half_fold` (panel frames of the 90x4
vertex folded along a midline) and :func:`dihedral_angles` (fold angles measured on 3D
coordinates).

Planes: ``'xy'`` writes 2D coordinates ``[u, v]`` (faces counter-clockwise seen from +z);
``'y0'`` writes ``[u, 0, -v]``, the y = 0 plane of Origami Simulator exports, faces
counter-clockwise seen from +y; ``'y0_flipped'`` writes ``[u, 0, v]``: faces clockwise seen
from +y (counter-clockwise seen from -y).  Either way the faces are counter-clockwise in
``(u, v)`` unless ``clockwise``, so the creases keep their order in ``(u, v)``.
"""

from typing import List, Optional, Sequence

import numpy as np

#: Maps of ``(u, v)`` to 3D: images of the u and v axes (None: 2D coordinates).
PLANES = {'xy': None, 'y0': ((1, 0, 0), (0, 0, -1)), 'y0_flipped': ((1, 0, 0), (0, 0, 1))}
#: Unit normal seen from which the faces of each plane are counter-clockwise.
NORMALS = {'xy': (0, 0, 1), 'y0': (0, 1, 0), 'y0_flipped': (0, -1, 0)}
#: The paper's flat-foldable degree-6 vertex, deg (Kawasaki: 45 + 65 + 70 = 180).
PAPER_SECTORS_DEG = (45.0, 30.0, 65.0, 50.0, 70.0, 100.0)


def sector_spokes(sectors_deg: Sequence[float], start_deg: float = 0.0) -> List[float]:
    """Spoke angles (deg) that bound the given sectors, the first at ``start_deg``."""
    return [start_deg + float(s) for s in np.concatenate([[0.0], np.cumsum(sectors_deg)[:-1]])]


def vertex_doc(spokes_deg: Sequence[float], assignment: str,
               fold_angles_deg: Optional[Sequence[Optional[float]]] = None, *,
               extra_flat_deg: Sequence[float] = (), radius: float = 1.0, plane: str = 'xy',
               noise: float = 0.0, seed: int = 0, triangulate: bool = False,
               angles_in_frame: bool = False, shuffle_edges: bool = False,
               clockwise: bool = False) -> dict:
    """A FOLD dict of a one-vertex pattern on a square sheet.

    Parameters
    ----------
    spokes_deg : sequence of float
        Directions of the creases from the centre, deg, in ``(u, v)``.
    assignment : str
        One letter (M, V, F, U) per entry of ``spokes_deg``.
    fold_angles_deg : sequence of float or None, optional
        One per entry of ``spokes_deg`` (None entries are written ``null``); no
        ``edges_foldAngle`` at all when omitted.
    extra_flat_deg : sequence of float
        More spokes, F (facet lines through a panel, fold angle 0).
    noise : float
        Every coordinate in the plane moves by a uniform draw in ``[-noise, noise]``.
    triangulate : bool
        Split every face with more than 3 vertices by F chords from its first border vertex.
    angles_in_frame : bool
        Frame 0 has no fold angles: they are in ``file_frames[1]`` (class foldedForm,
        inheriting from ``file_frames[0]``, itself inheriting from frame 0).
    clockwise : bool
        Write every face clockwise in ``(u, v)``: the pattern's normal is then the other
        side of the plane (``-NORMALS[plane]``) and its creases turn the other way.
    """
    spokes = sorted(zip(list(spokes_deg) + list(extra_flat_deg),
                        assignment + 'F' * len(extra_flat_deg),
                        list(fold_angles_deg or [0] * len(spokes_deg)) + [0] * len(
                            extra_flat_deg)), key=lambda s: s[0] % 360)
    angles = [s[0] % 360 for s in spokes]
    uv, edges, faces = _mesh(angles, radius, triangulate)
    faces = [f[::-1] for f in faces] if clockwise else faces
    border = len(uv) - 1
    letters = [s[1] for s in spokes] + ['B'] * border + ['F'] * (len(edges) - len(spokes) - border)
    folds = [s[2] for s in spokes] + [0] * (len(edges) - len(spokes))
    rng = np.random.default_rng(seed)
    coords = np.array(uv) + rng.uniform(-noise, noise, (len(uv), 2))
    if shuffle_edges:
        order = rng.permutation(len(edges))
        edges = [edges[e][::int(rng.choice([-1, 1]))] for e in order]
        letters, folds = [letters[e] for e in order], [folds[e] for e in order]
    doc = {'file_spec': 1.1, 'file_creator': 'test/fold_bases.py', 'file_classes':
           ['singleModel'], 'frame_classes': ['creasePattern'],
           'vertices_coords': _embed(coords, plane), 'edges_vertices': edges,
           'edges_assignment': letters, 'faces_vertices': faces,
           'test:spokes_deg': [float(a) for a in angles]}
    if plane == 'xy':
        doc['frame_attributes'] = ['2D']
    if fold_angles_deg is not None:
        _put_fold_angles(doc, folds, angles_in_frame)
    return doc


def _put_fold_angles(doc: dict, folds: list, in_frame: bool) -> None:
    """Write ``folds`` as ``edges_foldAngle`` of frame 0, or of ``file_frames[1]`` (class
    foldedForm) with ``in_frame``."""
    if in_frame:
        doc['file_frames'] = [
            {'frame_classes': ['creasePattern'], 'frame_inherit': True, 'frame_parent': 0},
            {'frame_classes': ['foldedForm'], 'frame_inherit': True, 'frame_parent': 1,
             'edges_foldAngle': folds}]
    else:
        doc['edges_foldAngle'] = folds


def _mesh(angles: List[float], radius: float, triangulate: bool):
    """Vertices ``(u, v)``, edges (spokes, border, chords) and faces of the square sheet."""
    corners = [c for c in (45, 135, 225, 315) if min(abs(c - a) for a in angles) > 1e-9]
    uv = [(0.0, 0.0)] + [_border_point(a, radius) for a in angles + corners]
    ring = sorted(range(1, len(uv)), key=lambda v: (angles + corners)[v - 1])
    edges = [[0, j + 1] for j in range(len(angles))]
    edges += [[a, b] for a, b in zip(ring, ring[1:] + ring[:1])]
    faces: List[List[int]] = []
    for j in range(len(angles)):
        arc = _arc(ring, j + 1, (j + 1) % len(angles) + 1)
        faces += _triangles(arc, edges) if triangulate else [[0] + arc]
    return uv, edges, faces


def square_base(**options) -> dict:
    """Preliminary fold (square base): 8 spokes at 45 deg.  Six fold fully: four valleys and
    two mountains (Maekawa: |M - V| = 2); the diagonal half-creases 1 and 5, in the middle
    of the base's front and back faces, end flat (U, 0 deg)."""
    return vertex_doc(range(0, 360, 45), 'VUVMVUVM', [180, 0, 180, -180, 180, 0, 180, -180],
                      **options)


def waterbomb_base(reverse: bool = False, **options) -> dict:
    """Waterbomb base: both diagonals M -180 and the u midline V +180 (swapped if reverse)."""
    letters, angles = ('MVVMVV', [-180, 180, 180, -180, 180, 180]) if reverse else \
        ('VMMVMM', [180, -180, -180, 180, -180, -180])
    return vertex_doc([0, 45, 135, 180, 225, 315], letters, angles, **options)


def vertex_90x4(assignment: str = 'UUUU', fold_angles_deg=None, **options) -> dict:
    """Two full midlines: four 90 deg sectors, spokes at 0, 90, 180, 270 deg."""
    return vertex_doc([0, 90, 180, 270], assignment, fold_angles_deg, **options)


def degree4_vertex(a_deg: float, b_deg: float, assignment: str = 'VVVM',
                   fold_angles_deg=None, start_deg: float = 0.0, **options) -> dict:
    """Flat-foldable degree-4 vertex, sectors ``(a, b, 180 - a, 180 - b)`` deg."""
    spokes = sector_spokes([a_deg, b_deg, 180 - a_deg, 180 - b_deg], start_deg)
    return vertex_doc(spokes, assignment, fold_angles_deg, **options)


def degree6_vertex(sectors_deg: Sequence[float] = PAPER_SECTORS_DEG, assignment: str = 'VMVVMV',
                   fold_angles_deg=None, start_deg: float = 0.0, **options) -> dict:
    """Degree-6 vertex (flat-foldable by default: the paper's 45-30-65-50-70-100)."""
    return vertex_doc(sector_spokes(sectors_deg, start_deg), assignment, fold_angles_deg,
                      **options)


def rotation(axis: int, angle: float) -> np.ndarray:
    """Right-handed rotation by ``angle`` (rad) about coordinate axis ``axis`` (0, 1, 2)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = np.eye(3)
    out[i, i], out[i, j], out[j, i], out[j, j] = c, -s, s, c
    return out


def half_fold(thetas: np.ndarray) -> np.ndarray:
    """Panel frames of the 90x4 vertex folded in valley along crease 0 and 2 by ``theta``."""
    flat = [rotation(2, k * np.pi / 2) for k in range(4)]
    return np.array([[flat[0], flat[1], rotation(0, -t) @ flat[2], rotation(0, -t) @ flat[3]]
                     for t in thetas])


def face_normals(coords: np.ndarray, faces: list) -> np.ndarray:
    """Unit normals of the faces (Newell), shape (F, 3): faces counter-clockwise seen from it."""
    areas = np.array([np.cross(coords[f], np.roll(coords[f], -1, axis=0)).sum(axis=0)
                      for f in faces])
    return areas / np.linalg.norm(areas, axis=1, keepdims=True)


def dihedral_angles(coords: np.ndarray, edges: list, faces: list) -> np.ndarray:
    """Fold angle of every edge from 3D coordinates, rad, valley positive (0 on the border).

    About ``u -> v``, the rotation carrying the normal of the face on the right (it lists
    ``v, u``) to the normal of the face on the left (it lists ``u, v``).
    """
    normals = face_normals(coords, faces)
    sides = {(f[i - 1], f[i]): k for k, f in enumerate(faces) for i in range(len(f))}
    out = np.zeros(len(edges))
    for e, (u, v) in enumerate(edges):
        if (u, v) in sides and (v, u) in sides:
            left, right = normals[sides[u, v]], normals[sides[v, u]]
            axis = (coords[v] - coords[u]) / np.linalg.norm(coords[v] - coords[u])
            out[e] = np.arctan2(np.cross(right, left) @ axis, right @ left)
    return out


def _border_point(angle_deg: float, radius: float) -> tuple:
    """Where the ray at ``angle_deg`` from the centre leaves the square, in ``(u, v)``."""
    c, s = np.cos(np.radians(angle_deg)), np.sin(np.radians(angle_deg))
    point = np.array([c, s]) * radius / max(abs(c), abs(s))
    snapped = np.where(np.isclose(np.abs(point), radius, rtol=0, atol=1e-12 * radius),
                       np.sign(point) * radius, point)
    snapped[np.abs(snapped) < 1e-12 * radius] = 0.0
    return float(snapped[0]), float(snapped[1])


def _arc(ring: List[int], first: int, last: int) -> List[int]:
    """Border vertices from ``first`` to ``last``, counter-clockwise."""
    i, arc = ring.index(first), [first]
    while arc[-1] != last:
        i = (i + 1) % len(ring)
        arc.append(ring[i])
    return arc


def _triangles(arc: List[int], edges: List[List[int]]) -> List[List[int]]:
    """Fan of the face ``[0] + arc`` from ``arc[0]``; appends the chords to ``edges``."""
    if len(arc) == 2:
        return [[0] + arc]
    fan = [[arc[0], arc[t], arc[t + 1]] for t in range(1, len(arc) - 1)]
    edges += [[arc[0], arc[t]] for t in range(2, len(arc))]
    return fan + [[arc[0], arc[-1], 0]]


def _embed(coords: np.ndarray, plane: str) -> list:
    """``(u, v)`` coordinates in the named plane, as JSON lists."""
    if PLANES[plane] is None:
        return coords.tolist()
    axes = np.array(PLANES[plane], dtype=float)
    return (coords @ axes + 0.0).tolist()
