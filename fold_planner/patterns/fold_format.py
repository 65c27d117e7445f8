"""FOLD documents in: read, resolve frames and validate a flat crease pattern (spec 1.1 / 1.2).

FOLD gives angles in degrees (``edges_foldAngle``, valley positive, in [-180, 180]);
:class:`FoldDocument` carries them in radians.  Frame 0 is the top-level dictionary minus
its ``file_...`` keys; ``file_frames[i]`` is frame ``i + 1`` and, with ``frame_inherit:
true``, takes every key it lacks from its ``frame_parent`` (recursively).  Frame 0 must be a
flat crease pattern: planar, no duplicate or unused vertex, faces all counter-clockwise seen
from one side of the plane (that side's unit normal is :attr:`FoldDocument.normal`).
Edges are assigned B, M, V, F or U; the cuts (C) and joins (J) of FOLD 1.2 are refused.
"""

import copy
import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Tuple, Union

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.tolerances import ANGLE_TOLERANCE_DEG, DUPLICATE_TOLERANCE, PLANARITY_TOLERANCE

#: Edge assignment letters read (FOLD ``edges_assignment``); C and J are refused.
ASSIGNMENTS = 'BMVFU'

_UNSUPPORTED = {'C': 'a cut (C, FOLD 1.2)', 'J': 'a join (J, FOLD 1.2)'}
#: A generic unit direction: vertices sorted along it, duplicates are neighbours.
_DIRECTION = np.array([0.5377, 0.8431, 0.0139]) / np.linalg.norm([0.5377, 0.8431, 0.0139])

Source = Union[str, os.PathLike, Mapping[str, Any]]


class FoldFileError(FoldInputError):
    """A FOLD document that is malformed or not a crease pattern this package reads."""


@dataclass(frozen=True, eq=False)
class FoldDocument:
    """One frame of a FOLD document, validated, with frame 0's flat geometry.

    Attributes
    ----------
    vertices_coords : ndarray, shape (V, 3)
        Coordinates of the frame read (2D files padded with ``z = 0``).
    edges_vertices : ndarray of int, shape (E, 2)
    edges_assignment : ndarray of str, shape (E,)
        One of ``B M V F U``; ``U`` where the file gives none.
    edges_fold_angle : ndarray, shape (E,)
        rad, valley positive; nan where the file gives ``null`` or no angle.
    faces_vertices : list of list of int
        Counter-clockwise seen from :attr:`normal`.
    frames : list of dict
        Every frame of the file, inheritance applied (frame 0 first).
    raw : dict
        The document as parsed.
    frame : int
        Index of the frame read.
    flat_coords : ndarray, shape (V, 3)
        Frame 0's coordinates (the flat crease pattern).
    normal : ndarray, shape (3,)
        Unit normal of frame 0's plane; the faces are counter-clockwise seen from its side.
    edges_faces : ndarray of int, shape (E, 2)
        Face on the left of ``u -> v`` (it lists ``u, v`` in this order) and face on the
        right, ``-1`` where there is none (a boundary edge).
    """

    vertices_coords: np.ndarray
    edges_vertices: np.ndarray
    edges_assignment: np.ndarray
    edges_fold_angle: np.ndarray
    faces_vertices: List[List[int]]
    frames: List[Dict[str, Any]]
    raw: Dict[str, Any]
    frame: int
    flat_coords: np.ndarray
    normal: np.ndarray
    edges_faces: np.ndarray


def read_fold(source: Source, frame: int = 0) -> FoldDocument:
    """Read and validate a FOLD document: the :class:`FoldDocument` of one of its frames.

    Parameters
    ----------
    source : str, path-like or dict
        Path of a ``.fold`` (JSON) file, or the already parsed document.
    frame : int
        Which frame to read (0, the top level, by default; ``i + 1`` for ``file_frames[i]``).
        Its coordinates, assignment and fold angles are returned; its mesh (edges, faces)
        must be frame 0's, whose flat geometry is always validated and returned too.

    Raises
    ------
    FoldFileError
        Malformed JSON, wrong types, missing keys, a mesh or geometry that is not a flat
        crease pattern, or fold angles and assignments that contradict each other; the
        message names the field and the index.
    """
    raw = _load(source)
    frames = resolve_frames(raw)
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) \
            or not 0 <= frame < len(frames):
        raise FoldFileError(f'frame: {frame!r} does not exist ({len(frames)} frames)')
    frame = int(frame)
    flat = _coords(frames[0], '')
    edges = _edges(frames[0], len(flat))
    faces = _faces(frames[0], len(flat))
    edges_faces = _edges_faces(faces, edges)
    _check_used(flat, edges)
    normal = _flat_normal(flat, faces)
    prefix = f'file_frames[{frame - 1}].' if frame else ''
    chosen = frames[frame]
    for key in ('edges_vertices', 'faces_vertices'):
        if chosen.get(key) != frames[0].get(key):
            raise FoldFileError(f'{prefix}{key}: differs from frame 0; frames that change the '
                                'mesh are not supported')
    coords = _coords(chosen, prefix) if frame else flat
    if len(coords) != len(flat):
        raise FoldFileError(f'{prefix}vertices_coords: {len(coords)} vertices, frame 0 has '
                            f'{len(flat)}')
    assignment = _assignment(chosen, edges_faces, prefix)
    angles = _fold_angles(chosen, assignment, prefix)
    return FoldDocument(coords, edges, assignment, angles, faces, frames, raw, frame, flat,
                        normal, edges_faces)


def resolve_frames(raw: Mapping[str, Any]) -> List[Dict[str, Any]]:
    """Every frame of a document, inheritance applied.

    Returns
    -------
    list of dict
        Frame 0 (the top-level keys but ``file_...``) then ``file_frames`` in order; a frame
        with ``frame_inherit: true`` holds every key of its ``frame_parent`` (itself resolved)
        that it does not set.  A frame that inherits without a parent inherits nothing.
    """
    children = raw.get('file_frames', [])
    if not isinstance(children, list) or not all(isinstance(f, dict) for f in children):
        raise FoldFileError('file_frames: must be a list of frame objects')
    own = [{k: v for k, v in raw.items() if not k.startswith('file_')}] + list(children)
    resolved: Dict[int, Dict[str, Any]] = {0: copy.deepcopy(own[0])}
    for start in range(1, len(own)):
        chain: List[int] = []
        node = start
        while node not in resolved:
            if node in chain:
                raise FoldFileError(f'file_frames[{start - 1}]: frame_parent chain loops '
                                    f'through frames {chain}')
            chain.append(node)
            parent = _parent(own, node)
            if parent == node:
                break
            node = parent
        for index in reversed(chain):
            parent = _parent(own, index)
            inherited = resolved[parent] if parent != index else {}
            resolved[index] = {**inherited, **copy.deepcopy(own[index])}
    return [resolved[i] for i in range(len(own))]


def frames_with_class(doc: FoldDocument, frame_class: str) -> List[int]:
    """Indices of the frames whose ``frame_classes`` (inherited too) hold ``frame_class``.

    E.g. ``read_fold(path, frame=frames_with_class(read_fold(path), 'foldedForm')[0])``
    reads the target fold angles of a file whose crease pattern (frame 0) has none.  A
    ``frame_classes`` that is no list (``null``, a number) names no class.
    """
    return [i for i, f in enumerate(doc.frames)
            if isinstance(f.get('frame_classes'), list) and frame_class in f['frame_classes']]


def _parent(own: List[Dict[str, Any]], index: int) -> int:
    """Frame index ``own[index]`` inherits from (itself when it does not inherit)."""
    frame = own[index]
    if frame.get('frame_inherit') is not True or 'frame_parent' not in frame:
        return index
    parent = frame['frame_parent']
    if isinstance(parent, bool) or not isinstance(parent, int) \
            or not 0 <= parent < len(own) or parent == index:
        raise FoldFileError(f'file_frames[{index - 1}].frame_parent: {parent!r} is not another '
                            f'frame (0..{len(own) - 1})')
    return parent


def _load(source: Source) -> Dict[str, Any]:
    """The parsed document from a path or a mapping."""
    if isinstance(source, Mapping):
        return dict(source)
    if not isinstance(source, (str, os.PathLike)):
        raise FoldFileError(f'source: expected a path or a dict, got {type(source).__name__}')
    name = os.fspath(source)
    try:
        with open(source, encoding='utf-8') as stream:
            data = json.load(stream)
    except OSError as exc:
        raise FoldFileError(f'{name}: cannot read ({exc.strerror})') from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise FoldFileError(f'{name}: not valid JSON ({exc})') from None
    if not isinstance(data, dict):
        raise FoldFileError(f'{name}: the top level must be a JSON object, got '
                            f'{type(data).__name__}')
    return data


def _field(frame: Mapping[str, Any], key: str, prefix: str, why: str = '') -> list:
    """A required list-valued key of a frame."""
    if key not in frame:
        raise FoldFileError(f'{prefix}{key}: missing (required{why})')
    value = frame[key]
    if not isinstance(value, list):
        raise FoldFileError(f'{prefix}{key}: must be a list, got {type(value).__name__}')
    return value


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _indices(item: Any, where: str, count: int, length: Tuple[int, int]) -> List[int]:
    """A list of ``length[0]..length[1]`` vertex indices below ``count``."""
    if not isinstance(item, list) or not length[0] <= len(item) <= length[1] \
            or not all(_is_number(i) and float(i).is_integer() for i in item):
        size = f'{length[0]}' if length[0] == length[1] else f'at least {length[0]}'
        raise FoldFileError(f'{where}: {item!r} is not a list of {size} vertex indices')
    for i in item:
        if not 0 <= i < count:
            raise FoldFileError(f'{where}: vertex {i} does not exist ({count} vertices)')
    return [int(i) for i in item]


def _coords(frame: Mapping[str, Any], prefix: str) -> np.ndarray:
    """``vertices_coords`` as an array of shape (V, 3)."""
    items = _field(frame, 'vertices_coords', prefix)
    out = np.zeros((len(items), 3))
    for v, item in enumerate(items):
        if not isinstance(item, list) or len(item) not in (2, 3) \
                or not all(_is_number(x) and np.isfinite(x) for x in item):
            raise FoldFileError(f'{prefix}vertices_coords[{v}]: {item!r} is not 2 or 3 finite '
                                'numbers')
        out[v, :len(item)] = item
    return out


def _edges(frame: Mapping[str, Any], count: int) -> np.ndarray:
    """``edges_vertices`` as an int array of shape (E, 2): no loop, no edge twice."""
    items = _field(frame, 'edges_vertices', '')
    seen: Dict[Tuple[int, int], int] = {}
    for e, item in enumerate(items):
        u, v = _indices(item, f'edges_vertices[{e}]', count, (2, 2))
        if u == v:
            raise FoldFileError(f'edges_vertices[{e}]: joins vertex {u} to itself')
        key = (min(u, v), max(u, v))
        if key in seen:
            raise FoldFileError(f'edges_vertices[{e}]: edge {key} is listed twice (also '
                                f'edges_vertices[{seen[key]}])')
        seen[key] = e
    return np.array(items, dtype=int).reshape(-1, 2)


def _faces(frame: Mapping[str, Any], count: int) -> List[List[int]]:
    """``faces_vertices``: lists of at least 3 vertex indices."""
    items = _field(frame, 'faces_vertices', '', ': a crease pattern needs its faces to find '
                   'its panels and boundary')
    if not items:
        raise FoldFileError("faces_vertices: empty: a crease pattern needs its faces")
    return [_indices(item, f'faces_vertices[{f}]', count, (3, count))
            for f, item in enumerate(items)]


def _edges_faces(faces: List[List[int]], edges: np.ndarray) -> np.ndarray:
    """Left and right face of every edge, shape (E, 2), -1 for none (see FoldDocument)."""
    index = {(int(u), int(v)): e for e, (u, v) in enumerate(edges)}
    out = np.full((len(edges), 2), -1)
    for f, face in enumerate(faces):
        for u, v in zip(face, face[1:] + face[:1]):
            e, side = (index[u, v], 0) if (u, v) in index else (index.get((v, u)), 1)
            if e is None:
                raise FoldFileError(f'faces_vertices[{f}]: ({u}, {v}) is not an edge (not in '
                                    'edges_vertices)')
            if out[e, side] >= 0:
                more = (f'more than two faces (faces_vertices[{out[e, 0]}], [{out[e, 1]}] and '
                        f'[{f}])' if out[e, 1 - side] >= 0 else 'two faces that run along it '
                        f'the same way, faces_vertices[{out[e, side]}] and [{f}] (faces must '
                        'all be counter-clockwise: not consistently oriented)')
                raise FoldFileError(f'edges_vertices[{e}]: edge ({u}, {v}) is in {more}')
            out[e, side] = f
    lonely = np.flatnonzero((out < 0).all(axis=1))
    if lonely.size:
        raise FoldFileError(f'edges_vertices[{lonely[0]}]: edge {edges[lonely[0]].tolist()} is '
                            'in no face of faces_vertices')
    return out


def _check_used(coords: np.ndarray, edges: np.ndarray) -> None:
    """Refuse duplicate vertices (closer than DUPLICATE_TOLERANCE x size) and unused ones."""
    size = float(np.linalg.norm(np.ptp(coords, axis=0))) if len(coords) else 0.0
    tol = DUPLICATE_TOLERANCE * size
    order = np.argsort(coords @ _DIRECTION, kind='stable')
    ranked = coords[order]
    for shift in range(1, len(coords)):
        near = np.abs((ranked[shift:] - ranked[:-shift]) @ _DIRECTION) <= tol
        if not near.any():
            break
        close = near & (np.linalg.norm(ranked[shift:] - ranked[:-shift], axis=1) <= tol)
        if close.any():
            i = int(np.flatnonzero(close)[0])
            a, b = sorted((order[i], order[i + shift]))
            raise FoldFileError(f'vertices_coords[{b}]: duplicate of vertex {a} (closer than '
                                f'{DUPLICATE_TOLERANCE:g} x size {size:.3g})')
    unused = np.setdiff1d(np.arange(len(coords)), edges.ravel())
    if unused.size:
        raise FoldFileError(f'vertices_coords[{unused[0]}]: vertex {unused[0]} is in no edge '
                            '(unused vertex)')


def _flat_normal(coords: np.ndarray, faces: List[List[int]]) -> np.ndarray:
    """Unit normal of frame 0's plane, seen from which every face is counter-clockwise."""
    size = float(np.linalg.norm(np.ptp(coords, axis=0))) if len(coords) else 0.0
    centred = coords - (coords.mean(axis=0) if len(coords) else 0.0)
    spread, axes = np.zeros(3), np.eye(3)
    if len(coords) >= 3:
        _, spread, axes = np.linalg.svd(centred, full_matrices=False)
    if spread[1] <= PLANARITY_TOLERANCE * size * np.sqrt(len(coords)) or size == 0:
        raise FoldFileError('vertices_coords: frame 0 is degenerate (its vertices are on a '
                            'line): it must be a flat crease pattern')
    normal = axes[2]
    off = centred @ normal
    worst = int(np.argmax(np.abs(off)))
    if abs(off[worst]) > PLANARITY_TOLERANCE * size:
        raise FoldFileError(f'vertices_coords[{worst}]: {abs(off[worst]):.3g} off the plane of '
                            f'frame 0 (tolerance {PLANARITY_TOLERANCE:g} x size {size:.3g}): '
                            'frame 0 must be a flat crease pattern')
    areas = np.array([_area_vector(coords[face]) @ normal for face in faces])
    tiny = np.flatnonzero(np.abs(areas) <= DUPLICATE_TOLERANCE * size ** 2)
    if tiny.size:
        raise FoldFileError(f'faces_vertices[{tiny[0]}]: zero area')
    if np.any(areas[0] * areas < 0):
        f = int(np.flatnonzero(areas[0] * areas < 0)[0])
        raise FoldFileError(f'faces_vertices[{f}]: clockwise where faces_vertices[0] is '
                            'counter-clockwise (FOLD faces are all counter-clockwise)')
    return normal * np.sign(areas[0])


def _area_vector(points: np.ndarray) -> np.ndarray:
    """Newell's vector area of a polygon, shape (3,): its normal times its area."""
    return 0.5 * np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)


def _assignment(frame: Mapping[str, Any], edges_faces: np.ndarray, prefix: str) -> np.ndarray:
    """``edges_assignment`` (``U`` when missing), checked against the faces of each edge."""
    count = len(edges_faces)
    items = frame.get('edges_assignment', ['U'] * count)
    if not isinstance(items, list) or len(items) != count:
        raise FoldFileError(f'{prefix}edges_assignment: must be a list of {count} letters '
                            '(one per edge)')
    sides = (edges_faces >= 0).sum(axis=1)
    for e, letter in enumerate(items):
        if isinstance(letter, str) and letter in _UNSUPPORTED:
            raise FoldFileError(f'{prefix}edges_assignment[{e}] = {letter!r}: '
                                f'{_UNSUPPORTED[letter]}; cuts and joins are not supported')
        if not isinstance(letter, str) or len(letter) != 1 or letter not in ASSIGNMENTS:
            raise FoldFileError(f'{prefix}edges_assignment[{e}] = {letter!r}: unknown '
                                f'assignment (one of {", ".join(ASSIGNMENTS)})')
        if (letter == 'B') != (sides[e] == 1) and letter in 'BMV':
            raise FoldFileError(f'{prefix}edges_assignment[{e}] = {letter!r} but the edge is in '
                                f'{sides[e]} face(s): B edges are in one face, creases in two')
    return np.array(items, dtype='<U1')


def _fold_angles(frame: Mapping[str, Any], assignment: np.ndarray, prefix: str) -> np.ndarray:
    """``edges_foldAngle`` (or the pre-1.1 ``edges_foldAngles``) in rad, nan where null."""
    key = 'edges_foldAngle' if 'edges_foldAngle' in frame else 'edges_foldAngles'
    items = frame.get(key, [None] * len(assignment))
    if not isinstance(items, list) or len(items) != len(assignment):
        raise FoldFileError(f'{prefix}{key}: must be a list of {len(assignment)} numbers or '
                            'nulls (one per edge)')
    out = np.full(len(items), np.nan)
    tol = ANGLE_TOLERANCE_DEG
    for e, (angle, letter) in enumerate(zip(items, assignment.tolist())):
        if angle is None:
            continue
        where = f'{prefix}{key}[{e}] = {angle!r}'
        if not _is_number(angle) or not abs(angle) <= 180 + tol:
            raise FoldFileError(f'{where}: a fold angle is a number of degrees in [-180, 180]')
        if (letter == 'M' and angle > tol) or (letter == 'V' and angle < -tol) \
                or (letter in 'FB' and abs(angle) > tol):
            rule = {'M': '<= 0 (valley positive)', 'V': '>= 0 (valley positive)'}
            raise FoldFileError(f'{where} contradicts edges_assignment {letter!r}: must be '
                                f'{rule.get(letter, "0")}')
        out[e] = np.radians(np.clip(angle, -180.0, 180.0))
    return out
