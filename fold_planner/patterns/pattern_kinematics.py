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

#: Closing creases measured together by :func:`closure_residual` (memory: states x block).
CLOSING_BLOCK = 64


@dataclass(frozen=True, eq=False)
class PanelTree:
    """A spanning tree of a pattern's panels over its creases and F edges.

    Attributes
    ----------
    base : int
        The panel held fixed.
    levels : list of ndarray, each (4, k) int
        Rows ``panel, parent, edge, sign``, one level of the walk after another (a level's
        parents are all in the levels before it): ``panel`` is reached from ``parent``
        across FOLD edge ``edge`` turning by ``sign * rho[edge]`` about
        ``edges_vertices[edge]``.
    closing : ndarray of int, shape (k,)
        Folding edges between two panels that the tree does not cross.
    """

    base: int
    levels: List[np.ndarray]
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
    seen, levels, level, used = {base}, [], [base], set()
    while level:
        steps = []
        for p in level:
            for q, e, sign in neighbours[p]:
                if q not in seen:
                    seen.add(q)
                    steps.append((q, p, e, sign))
                    used.add(e)
        if steps:
            levels.append(np.array(steps, dtype=int).T)
        level = [q for q, *_ in steps]
    return PanelTree(base, levels, np.array([e for e in joints if e not in used], dtype=int))


def rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about unit axes ``axis`` (..., 3) by ``angle`` (...),
    rad (broadcast against each other)."""
    axis = np.asarray(axis, dtype=float)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    zero = np.zeros_like(x)
    k = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(
        axis.shape[:-1] + (3, 3))
    angle = np.asarray(angle, dtype=float)
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _axes(pattern: CreasePattern, edges: np.ndarray
          ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flat ends ``a``, ``b`` (k, 3) of FOLD ``edges`` and their unit directions
    ``a -> b`` (k, 3)."""
    doc = pattern.doc
    a, b = doc.flat_coords[doc.edges_vertices[edges, 0]], doc.flat_coords[
        doc.edges_vertices[edges, 1]]
    return a, b, (b - a) / np.linalg.norm(b - a, axis=-1, keepdims=True)


def panel_poses(pattern: CreasePattern, fold_angles: np.ndarray,
                tree: PanelTree) -> Tuple[np.ndarray, np.ndarray]:
    """Rotations (..., P, 3, 3) and translations (..., P, 3) of every panel: a flat point
    ``x`` of panel ``p`` is at ``R[p] x + t[p]`` (m); ``fold_angles`` (..., E) rad by FOLD
    edge (values of edges that are not creases unused).  One level of the tree at a time."""
    rho = np.asarray(fold_angles, dtype=float)
    count = int(pattern.panels.max()) + 1
    rot = np.broadcast_to(np.eye(3), rho.shape[:-1] + (count, 3, 3)).copy()
    shift = np.zeros(rho.shape[:-1] + (count, 3))
    for panel, parent, e, sign in tree.levels:
        a, _, axis = _axes(pattern, e)
        turn = rotation(axis, sign * rho[..., e])                      # (..., k, 3, 3)
        up = rot[..., parent, :, :]
        rot[..., panel, :, :] = up @ turn
        moved = a - np.einsum('...kij,kj->...ki', turn, a)
        shift[..., panel, :] = np.einsum('...kij,...kj->...ki', up, moved) \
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
    size = float(np.linalg.norm(np.ptp(doc.flat_coords, axis=0)))
    worst = np.zeros(np.shape(fold_angles)[:-1])
    for at in range(0, len(tree.closing), CLOSING_BLOCK):
        e = tree.closing[at:at + CLOSING_BLOCK]
        right, left = pattern.panels[doc.edges_faces[e, 1]], pattern.panels[doc.edges_faces[e, 0]]
        _, b, axis = _axes(pattern, e)
        turn = rotation(axis, np.asarray(fold_angles, dtype=float)[..., e])
        miss = np.abs(rot[..., right, :, :] @ turn - rot[..., left, :, :]).max(axis=(-1, -2))
        far = np.einsum('...kij,kj->...ki', rot[..., right, :, :] - rot[..., left, :, :], b) \
            + shift[..., right, :] - shift[..., left, :]
        worst = np.maximum(worst, np.maximum(miss * size, np.linalg.norm(far, axis=-1))
                           .max(axis=-1))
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
