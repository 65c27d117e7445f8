"""A crease pattern with one interior vertex -> a single-vertex fold, and its animation out.

Conventions (DESIGN.md section 2): radians; creases ``0..n-1`` counter-clockwise around the
apex seen from the side of the pattern's normal, panel ``i`` between crease ``i`` and crease
``i + 1``; valley positive.  The normal is the one seen from which FOLD's ``faces_vertices``
are counter-clockwise, so that a FOLD valley (``edges_foldAngle > 0``) is a valley here.
F edges (facet lines that stay flat) are merged: the faces on either side of one are one
rigid panel, and an F edge at the apex is not a crease.

Which frame gives the assignment and target fold angles is the document's: read the file
with ``read_fold(path, frame=k)`` (e.g. ``k`` from
``frames_with_class(doc, 'foldedForm')``) when frame 0 has no ``edges_foldAngle``; the
geometry is always frame 0's, the flat pattern.
"""

import copy
import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Tuple, Union

import numpy as np

from fold_planner.patterns.fold_format import FoldDocument, FoldFileError
from fold_planner.tolerances import CLOSURE_LIMIT, ROTATION_TOLERANCE, SECTOR_MARGIN


@dataclass(frozen=True, eq=False)
class VertexPattern:
    """The single-vertex fold of a crease pattern's interior vertex.

    Attributes
    ----------
    apex : int
        Index of the interior vertex.
    sector_angles : ndarray, shape (n,)
        rad, panel ``i`` between crease ``i`` and ``i + 1``; rescaled to sum to ``2 pi``.
    assignment : str
        ``n`` letters, each M, V or U (F edges are merged, not creases).
    target_fold_angles : ndarray, shape (n,)
        rad, valley positive, from the document's frame; nan where it gives none.
    crease_edges : ndarray of int, shape (n,)
        FOLD edge index of crease ``i``; crease 0 is the crease of smallest edge index.
    flat_edges : list of int
        Every F edge of the pattern (each merged into a panel).
    closure_error : float
        rad, ``|sum of the measured sector angles - 2 pi|`` before rescaling.
    base_face : int
        A face of panel 0 (the face just counter-clockwise of crease 0), held fixed.
    normal : ndarray, shape (3,)
        Unit normal of the flat pattern; faces are counter-clockwise seen from it.
    origin : ndarray, shape (3,)
        The apex's coordinates.
    x_axis : ndarray, shape (3,)
        Unit direction of crease 0 in the pattern's coordinates (in its plane).
    face_panels : ndarray of int, shape (F,)
        Panel of every face.
    vertex_panels : ndarray of int, shape (V,)
        Panel each vertex is placed with: the apex panel 0, the far end of crease ``i``
        panel ``i``, any other vertex the panel of its faces.
    vertex_uv : ndarray, shape (V, 2)
        Coordinates in the frame of that panel, flat: ``x`` along the panel's first crease,
        ``y`` towards its next crease (counter-clockwise), origin at the apex.
    """

    apex: int
    sector_angles: np.ndarray
    assignment: str
    target_fold_angles: np.ndarray
    crease_edges: np.ndarray
    flat_edges: List[int]
    closure_error: float
    base_face: int
    normal: np.ndarray
    origin: np.ndarray
    x_axis: np.ndarray
    face_panels: np.ndarray
    vertex_panels: np.ndarray
    vertex_uv: np.ndarray

    @property
    def n(self) -> int:
        """Number of creases."""
        return len(self.crease_edges)


def vertex_pattern(doc: FoldDocument) -> VertexPattern:
    """The single-vertex fold of a pattern with exactly one interior vertex.

    A vertex is interior when it is on no boundary edge (B, or in one face only).  Creases
    are ordered counter-clockwise seen from ``doc.normal``, starting from the crease of
    smallest FOLD edge index.  Sector angles are the angles at the apex between consecutive
    non-F creases (3D angles of frame 0, so that a slightly conical sheet shows); their sum
    may differ from ``2 pi`` by at most :data:`CLOSURE_LIMIT` (reported as
    ``closure_error``), and is then rescaled to exactly ``2 pi``.

    Raises
    ------
    FoldFileError
        Not exactly one interior vertex, a crease away from the apex, a sector of pi or more
        (after merging F edges), a closure error above the limit, or faces that do not form
        one disk around the apex.
    """
    apex = _apex(doc)
    spokes, faces = walk_around(doc, apex)
    letters = doc.edges_assignment
    creases = [k for k, e in enumerate(spokes) if letters[e] != 'F']
    sectors = measured_sectors(doc, apex, spokes, creases)
    total = float(sectors.sum())
    closure = abs(total - 2 * np.pi)
    if closure > CLOSURE_LIMIT:
        raise FoldFileError(f'sector angles at vertex {apex} sum to {np.degrees(total):.9g} '
                            f'deg, {closure:.3g} rad off 2 pi (limit {CLOSURE_LIMIT:g} rad): '
                            'the pattern is not developable')
    panel_of_spoke = np.cumsum([letters[e] != 'F' for e in spokes]) - 1
    seeds = {f: int(panel_of_spoke[k]) for k, f in enumerate(faces)}
    face_panels = _face_panels(doc, seeds)
    crease_edges = np.array([spokes[k] for k in creases])
    ends = doc.edges_vertices[crease_edges].sum(axis=1) - apex
    directions = doc.flat_coords[ends] - doc.flat_coords[apex]
    directions -= np.outer(directions @ doc.normal, doc.normal)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    vertex_panels = np.full(len(doc.flat_coords), len(creases))
    for f, face in enumerate(doc.faces_vertices):
        vertex_panels[face] = np.minimum(vertex_panels[face], face_panels[f])
    vertex_panels[ends] = np.arange(len(creases))
    vertex_panels[apex] = 0
    offsets = doc.flat_coords - doc.flat_coords[apex]
    x_axes = directions[vertex_panels]
    y_axes = np.cross(doc.normal, x_axes)
    uv = np.stack([(offsets * x_axes).sum(axis=1), (offsets * y_axes).sum(axis=1)], axis=1)
    return VertexPattern(
        apex=apex, sector_angles=sectors * (2 * np.pi / total),
        assignment=''.join(letters[crease_edges]),
        target_fold_angles=doc.edges_fold_angle[crease_edges].copy(),
        crease_edges=crease_edges, flat_edges=np.flatnonzero(letters == 'F').tolist(),
        closure_error=closure, base_face=faces[0], normal=doc.normal.copy(),
        origin=doc.flat_coords[apex].copy(), x_axis=directions[0], face_panels=face_panels,
        vertex_panels=vertex_panels, vertex_uv=uv)


def animation(pattern: VertexPattern, doc: FoldDocument, panel_frames: Any, fold_angles: Any,
              frame_stride: int = 1) -> Dict[str, Any]:
    """A FOLD animation (spec 1.2) of a trajectory of the pattern's fold.

    Parameters
    ----------
    pattern : VertexPattern
        ``vertex_pattern(doc)``.
    doc : FoldDocument
        The document read; its frame 0 becomes the animation's frame 0, unchanged.
    panel_frames : array_like, shape (N, n, 3, 3)
        Rotation of panel ``i`` in the frame of panel 0 at trajectory point ``k`` (columns
        ``x = P[i]``, ``y = z x x``, ``z`` = panel normal); the identity for panel 0 holds
        the base face where it is in the flat pattern.
    fold_angles : array_like, shape (N, n)
        rad, valley positive.
    frame_stride : int
        Keep every ``frame_stride``-th trajectory point (the last one always).

    Returns
    -------
    dict
        ``file_frames`` holds one frame per point kept: ``frame_inherit`` from frame 0,
        class ``foldedForm``, 3D ``vertices_coords`` (vertex at ``(u, v)`` of panel ``i``:
        ``origin + M @ panel_frames[k, i] @ (u, v, 0)`` with ``M = [x_axis, normal x
        x_axis, normal]``), ``edges_foldAngle`` in degrees (0 for B and F edges) and
        ``frame_fold_planner:point``, the index of the trajectory point.
    """
    rotations, angles = _trajectory(pattern, doc, panel_frames, fold_angles)
    if isinstance(frame_stride, bool) or not isinstance(frame_stride, (int, np.integer)) \
            or frame_stride < 1:
        raise FoldFileError(f'frame_stride: {frame_stride!r} must be a positive integer')
    points = list(range(0, len(rotations), int(frame_stride)))
    if points and points[-1] != len(rotations) - 1:
        points.append(len(rotations) - 1)
    basis = np.stack([pattern.x_axis, np.cross(pattern.normal, pattern.x_axis),
                      pattern.normal], axis=1)
    local = np.hstack([pattern.vertex_uv, np.zeros((len(pattern.vertex_uv), 1))])
    turned = np.einsum('kvij,vj->kvi', rotations[points][:, pattern.vertex_panels], local)
    coords = pattern.origin + turned @ basis.T
    degrees = np.zeros((len(points), len(doc.edges_vertices)))
    degrees[:, pattern.crease_edges] = np.degrees(angles[points])
    return animation_document(doc, coords, degrees,
                              [{'frame_fold_planner:point': k} for k in points])


def animation_document(doc: FoldDocument, coords: np.ndarray, degrees: np.ndarray,
                       marks: List[Dict[str, Any]]) -> Dict[str, Any]:
    """A FOLD 1.2 animation: frame 0 the document's frame 0 as read, then one frame per
    row of ``coords`` (N, V, 3), m, and ``degrees`` (N, E) (``edges_foldAngle``):
    ``frame_inherit`` from frame 0, class ``foldedForm``, ``frame_attributes`` 3D, and the
    custom keys of ``marks[k]``."""
    first = copy.deepcopy(doc.frames[0])
    extra: Dict[str, Any] = {}
    if isinstance(first.get('frame_attributes'), list):
        extra['frame_attributes'] = ['3D' if a == '2D' else a for a in first['frame_attributes']]
    frames = [{'frame_inherit': True, 'frame_parent': 0, 'frame_classes': ['foldedForm'],
               **extra, 'vertices_coords': xyz.tolist(), 'edges_foldAngle': deg.tolist(),
               **mark}
              for xyz, deg, mark in zip(coords, degrees, marks)]
    return {'file_spec': 1.2, 'file_creator': 'fold_planner',
            'file_classes': ['singleModel', 'animation'], **first, 'file_frames': frames}


def write_fold(path: Union[str, os.PathLike], fold: Mapping[str, Any]) -> None:
    """Write a FOLD dictionary (e.g. an :func:`animation`) as JSON, indent 1.

    Raises
    ------
    FoldFileError
        A value JSON cannot hold (NaN, infinity: FOLD writes ``null`` for a missing number,
        or a non-JSON type such as a numpy array).
    """
    try:
        text = json.dumps(fold, indent=1, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise FoldFileError(f'{os.fspath(path)}: cannot write: {exc} (FOLD is strict JSON)') \
            from None
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(text + '\n')


def _apex(doc: FoldDocument) -> int:
    """The only interior vertex, after checking that every crease ends there."""
    boundary = (doc.edges_assignment == 'B') | (doc.edges_faces < 0).any(axis=1)
    on_boundary = np.zeros(len(doc.flat_coords), bool)
    on_boundary[doc.edges_vertices[boundary].ravel()] = True
    interior = np.flatnonzero(~on_boundary)
    if len(interior) != 1:
        which = f' {interior[:8].tolist()}' if len(interior) else ''
        raise FoldFileError(f'vertices: {len(interior)} interior vertices{which}: a '
                            'single-vertex fold needs exactly one (plans and the node take '
                            'one so far; pattern info reads any number)')
    apex = int(interior[0])
    away = ~boundary & (doc.edges_assignment != 'F') & (doc.edges_vertices != apex).all(axis=1)
    if away.any():
        e = int(np.flatnonzero(away)[0])
        raise FoldFileError(f'edges_vertices[{e}]: crease {doc.edges_vertices[e].tolist()} '
                            f'({doc.edges_assignment[e]}) does not end at the apex, vertex '
                            f'{apex}: a single-vertex fold has all its creases there (make '
                            'facet lines F)')
    return apex


def walk_around(doc: FoldDocument, apex: int) -> Tuple[List[int], List[int]]:
    """Edges at the apex counter-clockwise (from the crease of smallest index), and faces.

    Returns
    -------
    spokes, faces : list of int
        Face ``faces[k]`` lies between edge ``spokes[k]`` and edge ``spokes[k + 1]``.
    """
    at_apex = np.flatnonzero((doc.edges_vertices == apex).any(axis=1))
    edge_to = {int(doc.edges_vertices[e].sum()) - apex: int(e) for e in at_apex}
    wedges: Dict[int, Tuple[int, int]] = {}
    for f, face in enumerate(doc.faces_vertices):
        where = [p for p, v in enumerate(face) if v == apex]
        if len(where) > 1:
            raise FoldFileError(f'faces_vertices[{f}]: passes twice through the apex, vertex '
                                f'{apex}')
        if where:
            p = where[0]
            wedges[face[(p + 1) % len(face)]] = (f, face[p - 1])
    creases = [e for e in at_apex if doc.edges_assignment[e] != 'F']
    if not creases:
        raise FoldFileError(f'vertex {apex}: every edge at the apex is F: no crease to fold')
    start = int(doc.edges_vertices[min(creases)].sum()) - apex
    spokes, faces, vertex = [], [], start
    while not spokes or vertex != start:
        face, after = wedges[vertex]
        spokes.append(edge_to[vertex])
        faces.append(face)
        vertex = after
    if len(faces) != len(wedges):
        raise FoldFileError(f'vertex {apex}: its faces form {len(wedges)} wedges but only '
                            f'{len(faces)} go once around it: the sheet is not a disk there')
    return spokes, faces


def measured_sectors(doc: FoldDocument, apex: int, spokes: List[int],
                     creases: List[int]) -> np.ndarray:
    """Angles between consecutive creases at the apex, rad, F edges merged."""
    ends = doc.edges_vertices[spokes].sum(axis=1) - apex
    rays = doc.flat_coords[ends] - doc.flat_coords[apex]
    after = np.roll(rays, -1, axis=0)
    cross = np.cross(rays, after)
    wedges = np.arctan2(np.linalg.norm(cross, axis=1), (rays * after).sum(axis=1))
    wedges = np.where(cross @ doc.normal < 0, 2 * np.pi - wedges, wedges)
    sectors, count = [], len(spokes)
    for i, k in enumerate(creases):
        span = (creases[(i + 1) % len(creases)] - k) % count or count
        inside = [(k + j) % count for j in range(span)]
        sector = float(wedges[inside].sum())
        if sector >= np.pi - SECTOR_MARGIN:
            merged = [spokes[j] for j in inside[1:]]
            after_merge = f' after merging flat facets F edges {merged}' if merged else ''
            raise FoldFileError(f'sector between edges {spokes[k]} and '
                                f'{spokes[(k + span) % count]} is {np.degrees(sector):.6g} '
                                f'deg{after_merge}: must be < 180')
        sectors.append(sector)
    return np.array(sectors)


def _face_panels(doc: FoldDocument, seeds: Dict[int, int]) -> np.ndarray:
    """Panel of every face: the apex faces' panels spread across F edges."""
    count = len(doc.faces_vertices)
    flat = (doc.edges_assignment == 'F') & (doc.edges_faces >= 0).all(axis=1)
    neighbours: List[List[int]] = [[] for _ in range(count)]
    for left, right in doc.edges_faces[flat]:
        neighbours[left].append(int(right))
        neighbours[right].append(int(left))
    panels = np.full(count, -1)
    for f, panel in seeds.items():
        panels[f] = panel
    stack = list(seeds)
    while stack:
        f = stack.pop()
        for g in neighbours[f]:
            if panels[g] < 0:
                panels[g] = panels[f]
                stack.append(g)
            elif panels[g] != panels[f]:
                raise FoldFileError(f'faces_vertices[{g}]: joined by F edges to panels '
                                    f'{panels[g]} and {panels[f]}: the sheet is not a disk '
                                    'around the apex')
    if (panels < 0).any():
        f = int(np.flatnonzero(panels < 0)[0])
        raise FoldFileError(f'faces_vertices[{f}]: in no panel (no chain of F edges joins it to '
                            'a face at the apex)')
    return panels


def _trajectory(pattern: VertexPattern, doc: FoldDocument, panel_frames: Any,
                fold_angles: Any) -> Tuple[np.ndarray, np.ndarray]:
    """Checked panel frames, shape (N, n, 3, 3), and fold angles, shape (N, n)."""
    if len(doc.flat_coords) != len(pattern.vertex_panels) \
            or len(doc.edges_vertices) <= pattern.crease_edges.max():
        raise FoldFileError('doc: not the document the pattern was read from')
    n = pattern.n
    try:
        rotations = np.asarray(panel_frames, dtype=float)
        angles = np.asarray(fold_angles, dtype=float)
    except (TypeError, ValueError):
        raise FoldFileError('panel_frames, fold_angles: must be numeric arrays') from None
    if rotations.ndim != 4 or rotations.shape[1:] != (n, 3, 3) or not len(rotations):
        raise FoldFileError(f'panel_frames: shape {rotations.shape}, expected (N, {n}, 3, 3)')
    if angles.shape != rotations.shape[:2]:
        raise FoldFileError(f'fold_angles: shape {angles.shape}, expected {rotations.shape[:2]}')
    if not (np.isfinite(rotations).all() and np.isfinite(angles).all()):
        raise FoldFileError('panel_frames, fold_angles: must be finite')
    gram = np.einsum('knji,knjl->knil', rotations, rotations) - np.eye(3)
    bad = (np.abs(gram).max(axis=(2, 3)) > ROTATION_TOLERANCE) | (np.linalg.det(rotations) < 0)
    if bad.any():
        k, i = np.argwhere(bad)[0]
        raise FoldFileError(f'panel_frames[{k}, {i}]: not a rotation matrix')
    return rotations, angles
