"""Forward kinematics by simplex placement, parameters from poses, fold angles, panel frames.

Crease directions ``P`` have shape ``(..., n, 3)`` (unit vectors from the
apex).  Outputs of :func:`crease_directions` are expressed in the base
panel's frame (DESIGN.md section 2): ``P[base]`` is ``+x`` and the base
panel's normal is ``+z``, which fixes the rigid motion.
"""

import numpy as np

from fold_planner.construction_tree import ConstructionTree
from fold_planner.spherical import apex_angle, central_angle, cross, place_third_vertex, unit


def place_tree(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Simplex placement over any tree, one level at a time.

    Parameters
    ----------
    lengths : ndarray, shape (..., 2 n - 3)
        Edge lengths by edge id, rad.
    signs : ndarray, shape (..., n - 2)

    Returns
    -------
    ndarray, shape (..., n, 3)
        Crease directions in the placement frame (root edge in the x-z plane).
    """
    batch = lengths.shape[:-1]
    points = np.zeros(batch + (tree.n, 3))
    u, v = tree.edge_endpoints(tree.root_edge)
    root = lengths[..., tree.root_edge]
    points[..., u, 2] = 1.0
    points[..., v, 0] = np.sin(root)
    points[..., v, 2] = np.cos(root)
    for level in tree.levels:
        a, b, c = tree.placement[level].T
        ac, bc = tree.child_edges[level].T
        points[..., c, :] = place_third_vertex(
            points[..., a, :], points[..., b, :], lengths[..., tree.parent_edge[level]],
            lengths[..., ac], lengths[..., bc], signs[..., level])
    return points


def _place_fan(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Simplex placement of ``fan:K`` by cumulative apex angles at ``K`` (vectorised)."""
    n, k = tree.n, tree.fan_anchor
    others, spokes, tri = tree.fan_spokes
    d = lengths[..., spokes]                                 # (..., n - 1)
    theta = apex_angle(lengths[..., others[:-1]], d[..., :-1], d[..., 1:])
    theta = theta * np.where(signs[..., tri] < 0, -1.0, 1.0)
    phi = np.concatenate([np.zeros(d.shape[:-1] + (1,)), np.cumsum(theta, axis=-1)], axis=-1)
    points = np.zeros(d.shape[:-1] + (n, 3))
    points[..., k, 2] = 1.0
    sin_d = np.sin(d)
    points[..., others, 0] = sin_d * np.cos(phi)
    points[..., others, 1] = sin_d * np.sin(phi)
    points[..., others, 2] = np.cos(d)
    return points


def panel_normals(points: np.ndarray) -> np.ndarray:
    """Unit normal ``P[i] x P[i+1]`` of every panel, shape (..., n, 3)."""
    return unit(cross(points, np.roll(points, -1, axis=-2)))


def panel_frames(points: np.ndarray) -> np.ndarray:
    """Panel frames: columns ``x = P[i]``, ``y = z x x``, ``z`` = normal; shape (..., n, 3, 3)."""
    z = panel_normals(points)
    return np.stack([points, cross(z, points), z], axis=-1)


def to_base_frame(points: np.ndarray, base_panel: int = 0) -> np.ndarray:
    """Express crease directions in the frame of panel ``base_panel``; shape kept."""
    frame = panel_frames(points[..., [base_panel, (base_panel + 1) % points.shape[-2]], :])
    return points @ frame[..., 0, :, :]


def crease_directions(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray,
                      base_panel: int = 0) -> np.ndarray:
    """Forward kinematics: crease directions from edge lengths and signs.

    Parameters
    ----------
    tree : ConstructionTree
    lengths : ndarray, shape (..., 2 n - 3)
        Sector angles then diagonals, rad (``DStretch.lengths``).
    signs : ndarray, shape (..., n - 2)
        Orientation signs; singular triangles may carry any sign.
    base_panel : int
        Panel whose frame the result is expressed in.

    Returns
    -------
    ndarray, shape (..., n, 3)
    """
    place = _place_fan if tree.fan_anchor is not None else place_tree
    return to_base_frame(place(tree, lengths, np.asarray(signs)), base_panel)


def fold_angles(points: np.ndarray) -> np.ndarray:
    """Fold angle of every crease, shape (..., n), rad in ``(-pi, pi]``.

    ``rho[i]`` rotates the normal of panel ``i - 1`` about ``+P[i]`` onto the
    normal of panel ``i``; 0 is unfolded.
    """
    normal = panel_normals(points)
    prev = np.roll(normal, 1, axis=-2)
    return np.arctan2(np.sum(cross(prev, normal) * points, axis=-1),
                      np.sum(prev * normal, axis=-1))


def edge_lengths(tree: ConstructionTree, points: np.ndarray) -> np.ndarray:
    """Central angles of all edges of the tree from crease directions, shape (..., 2 n - 3)."""
    ends = tree.edge_ends
    return central_angle(points[..., ends[:, 0], :], points[..., ends[:, 1], :])


def triangle_determinants(tree: ConstructionTree, points: np.ndarray) -> np.ndarray:
    """``det[P[i], P[j], P[k]]`` of every tree triangle, shape (..., n - 2)."""
    p = points[..., tree.triangles, :]                        # (..., n - 2, 3, 3)
    return np.sum(p[..., 0, :] * cross(p[..., 1, :], p[..., 2, :]), axis=-1)
