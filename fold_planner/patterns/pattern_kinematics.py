"""Forward kinematics of a crease pattern from the fold angles of its creases.

A spanning tree of the panels (faces merged across F edges) is walked from a base panel:
crossing crease ``a -> b`` (FOLD's ``edges_vertices`` order) from the face on its right to
the face on its left turns by the fold angle ``rho`` about the axis ``b - a`` through ``a``
(right-handed; DESIGN.md section 2: the normal of the right panel to that of the left, so
``rho > 0`` is a valley), the other way by ``-rho``.  Every pose is a rigid motion of the
flat panel, so every panel is rigid by construction; the creases the tree does not cross
are where closure shows: :func:`closure_residual` measures how far their two sides' poses
disagree (0 iff the loop around every interior vertex closes, on a disk).
"""

from dataclasses import dataclass
from functools import lru_cache
from typing import List, Tuple

import numpy as np

from fold_planner.patterns.crease_pattern import CreasePattern


@dataclass(frozen=True, eq=False)
class PanelTree:
    """A spanning tree of a pattern's panels over its creases and F edges.

    Attributes
    ----------
    base : int
        The panel held fixed.
    steps : list of (panel, parent, edge, sign)
        In walking order: ``panel`` is reached from ``parent`` across FOLD edge ``edge``
        turning by ``sign * rho[edge]`` about ``edges_vertices[edge]``.
    closing : ndarray of int, shape (k,)
        Folding edges between two panels that the tree does not cross.
    """

    base: int
    steps: List[Tuple[int, int, int, int]]
    closing: np.ndarray


def panel_tree(pattern: CreasePattern, base: int = 0) -> PanelTree:
    """The breadth-first panel tree from panel ``base``."""
    doc, panels = pattern.doc, pattern.panels
    joints = pattern.creases.tolist()
    count = int(panels.max()) + 1
    neighbours: List[List[Tuple[int, int, int]]] = [[] for _ in range(count)]
    for e in joints:
        right, left = (int(panels[f]) for f in doc.edges_faces[e][::-1])
        neighbours[right].append((left, e, 1))
        neighbours[left].append((right, e, -1))
    seen, steps, queue, used = {base}, [], [base], set()
    for p in queue:
        for q, e, sign in neighbours[p]:
            if q not in seen:
                seen.add(q)
                queue.append(q)
                steps.append((q, p, e, sign))
                used.add(e)
    return PanelTree(base, steps, np.array([e for e in joints if e not in used], dtype=int))


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about unit ``axis`` (3,) by ``angle`` (...), rad."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def panel_poses(pattern: CreasePattern, fold_angles: np.ndarray,
                tree: PanelTree) -> Tuple[np.ndarray, np.ndarray]:
    """Rotations (..., P, 3, 3) and translations (..., P, 3) of every panel: a flat point
    ``x`` of panel ``p`` is at ``R[p] x + t[p]`` (m); ``fold_angles`` (..., E) rad by FOLD
    edge (values of edges that are not creases unused)."""
    doc, rho = pattern.doc, np.asarray(fold_angles, dtype=float)
    count = int(pattern.panels.max()) + 1
    rot = np.broadcast_to(np.eye(3), rho.shape[:-1] + (count, 3, 3)).copy()
    shift = np.zeros(rho.shape[:-1] + (count, 3))
    for panel, parent, e, sign in tree.steps:
        a, b = doc.flat_coords[doc.edges_vertices[e]]
        axis = (b - a) / np.linalg.norm(b - a)
        turn = rotation(axis, sign * rho[..., e])
        rot[..., panel, :, :] = rot[..., parent, :, :] @ turn
        moved = a - turn @ a
        shift[..., panel, :] = (rot[..., parent, :, :] @ moved[..., None])[..., 0] \
            + shift[..., parent, :]
    return rot, shift


@lru_cache(maxsize=32)
def _vertex_panels(pattern: CreasePattern) -> np.ndarray:
    """A panel of every vertex (its first face's), shape (V,)."""
    out = np.zeros(len(pattern.doc.flat_coords), dtype=int)
    for f, face in reversed(list(enumerate(pattern.doc.faces_vertices))):
        out[face] = pattern.panels[f]
    return out


def vertex_coords(pattern: CreasePattern, rot: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """3D coordinates (..., V, 3), m, of every vertex, each placed with one of its panels."""
    p = _vertex_panels(pattern)
    x = pattern.doc.flat_coords
    return np.einsum('...vij,vj->...vi', rot[..., p, :, :], x) + shift[..., p, :]


def closure_residual(pattern: CreasePattern, fold_angles: np.ndarray, tree: PanelTree,
                     rot: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Largest disagreement (..., ) across the creases the tree does not cross: for each,
    the left panel's pose against the right panel's turned by the crease, in m at the
    crease's far end and rad-scaled rotation entries times the pattern size."""
    doc = pattern.doc
    if not len(tree.closing):
        return np.zeros(np.shape(fold_angles)[:-1])
    size = float(np.linalg.norm(np.ptp(doc.flat_coords, axis=0)))
    worst = np.zeros(np.shape(fold_angles)[:-1])
    for e in tree.closing.tolist():
        right, left = (int(pattern.panels[f]) for f in doc.edges_faces[e][::-1])
        a, b = doc.flat_coords[doc.edges_vertices[e]]
        turn = rotation((b - a) / np.linalg.norm(b - a), np.asarray(fold_angles)[..., e])
        want = rot[..., right, :, :] @ turn
        miss = np.abs(want - rot[..., left, :, :]).max(axis=(-1, -2)) * size
        far = (rot[..., right, :, :] @ b + shift[..., right, :]) \
            - (rot[..., left, :, :] @ b + shift[..., left, :])
        worst = np.maximum(worst, np.maximum(miss, np.linalg.norm(far, axis=-1)))
    return worst


def measured_fold_angles(pattern: CreasePattern, coords: np.ndarray) -> np.ndarray:
    """Fold angles of every crease from 3D vertex coordinates (..., V, 3), rad, shape
    (..., C) in the order of ``pattern.creases``: the right-handed turn about ``a -> b``
    from the right face's normal to the left face's (each face's normal its area vector,
    counter-clockwise)."""
    doc, x = pattern.doc, np.asarray(coords, dtype=float)
    normals = np.stack([np.cross(x[..., face, :], x[..., np.roll(face, -1), :]).sum(axis=-2)
                        for face in doc.faces_vertices], axis=-2)    # Newell: any polygon
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    e = pattern.creases
    left, right = doc.edges_faces[e, 0], doc.edges_faces[e, 1]
    a, b = x[..., doc.edges_vertices[e, 0], :], x[..., doc.edges_vertices[e, 1], :]
    axis = (b - a) / np.linalg.norm(b - a, axis=-1, keepdims=True)
    n_r, n_l = normals[..., right, :], normals[..., left, :]
    return np.arctan2(np.sum(axis * np.cross(n_r, n_l), axis=-1), np.sum(n_r * n_l, axis=-1))
