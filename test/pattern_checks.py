"""Checks of a pattern's configurations independent of the solver: every face rigid (all
pairwise distances of its vertices kept, each vertex placed once), fold angles measured as
dihedral angles of the placed faces, closure at every vertex, the assignment."""

import numpy as np

from fold_planner.patterns import pattern_kinematics as pk


def placed(pattern, state):
    """The vertices' 3D coordinates (V, 3) placed from the fold angles, and the closure
    residual (m) across the creases the panel tree does not cross."""
    tree = pk.panel_tree(pattern)
    rot, shift = pk.panel_poses(pattern, state.fold_angles, tree)
    return pk.vertex_coords(pattern, rot, shift), pk.closure_residual(
        pattern, state.fold_angles, tree, rot, shift)


def check_rigid(pattern, coords: np.ndarray) -> None:
    """Every face's pairwise distances equal the flat ones, to 1e-9 m."""
    flat = pattern.doc.flat_coords
    for face in pattern.doc.faces_vertices:
        d3 = np.linalg.norm(coords[face][:, None] - coords[face][None], axis=-1)
        d2 = np.linalg.norm(flat[face][:, None] - flat[face][None], axis=-1)
        assert np.abs(d3 - d2).max() < 1e-9


def check_state(pattern, state, driven) -> np.ndarray:
    """Every check of one state (``driven``: FOLD edge -> rad it must have); its fold angles
    by crease."""
    coords, closure = placed(pattern, state)
    assert closure < 1e-9 and state.coupling_residual < 1e-9
    check_rigid(pattern, coords)
    rho = state.fold_angles[pattern.creases]
    assert np.abs(pk.measured_fold_angles(pattern, coords) - rho).max() < 1e-9
    letters = pattern.doc.edges_assignment[pattern.creases]
    # a crease held flat may sit a hair past 0: the assignment's tolerance is 1e-9 rad
    assert np.all(rho[letters == 'M'] <= 1e-9) and np.all(rho[letters == 'V'] >= -1e-9)
    for e, angle in driven.items():
        assert abs(state.fold_angles[e] - angle) < 1e-9
    return rho
