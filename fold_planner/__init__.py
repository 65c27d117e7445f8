"""fold_planner: simplex-tree kinematics of single-vertex folds, closed loops and point sets
with a construction tree of tetrahedra.

The solver is pure numpy/scipy: import it without ROS::

    import numpy as np
    from fold_planner import SingleVertexFold

    fold = SingleVertexFold(np.radians([45, 30, 65, 50, 70, 100]))
    batch = fold.sample(100, rng=np.random.default_rng(0))
    batch.fold_angles          # (100, 6), rad
"""

from fold_planner.errors import EmptyStretchError, FoldInputError
from fold_planner.simplex.construction_tree import ConstructionTree, make_tree
from fold_planner.simplex.stretch import DStretch
from fold_planner.systems.framework import TetrahedralFramework
from fold_planner.systems.loops import PlanarLoop, SpatialLoop
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.systems.vertex_tetrahedra import TetrahedralVertexFold

#: The paper's 6-crease flat origami vertex, degrees: the default fold of the CLI and node.
DEFAULT_SECTOR_ANGLES_DEG = (45.0, 30.0, 65.0, 50.0, 70.0, 100.0)

__all__ = ['ConstructionTree', 'DEFAULT_SECTOR_ANGLES_DEG', 'Deformations', 'DStretch',
           'EmptyStretchError', 'FoldInputError', 'make_tree', 'PlanarLoop', 'SingleVertexFold',
           'SpatialLoop', 'TetrahedralFramework', 'TetrahedralVertexFold']
