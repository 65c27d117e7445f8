"""The fold services of ``fold_planner_node``: sample, forward kinematics, describe, set.

``~/sample_deformations`` draws deformations of a fold (the node's, or one given by a
FoldSpec), ``~/forward_kinematics`` builds one from shape parameters and signs,
``~/describe_fold`` reports a fold's DStretch and tree, and ``~/set_deformation`` makes a
deformation of the node's fold its current one (which the topics publish).
"""

import math
import threading

from rclpy.callback_groups import CallbackGroup

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.ros.sheet import Sheet
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner_interfaces.srv import (DescribeFold, ForwardKinematics, SampleDeformations,
                                         SetDeformation)

#: Largest ``count`` of one SampleDeformations request.
MAX_SERVICE_COUNT = 10_000
#: Largest ``count x n`` of one SampleDeformations request: every sample carries n panel
#: poses, and rclpy serialises an answer holding the interpreter (3.5 us per pose).
MAX_SERVICE_POSES = 100_000
#: Samplers the services offer.
SERVICE_METHODS = ('fast', 'uniform')
__all__ = ['FoldServices', 'MAX_SERVICE_POSES', 'MAX_SERVICE_COUNT', 'SERVICE_METHODS']


class FoldServices:
    """The fold services of a ``FoldPlannerNode``.

    Parameters
    ----------
    node : FoldPlannerNode
        Gives the folds, the current deformation and the message helpers.
    group : CallbackGroup
        Reentrant group of the services.
    lock : threading.RLock
        The node's state lock (set_deformation changes the state unless a path executes).
    """

    def __init__(self, node, group: CallbackGroup, lock: threading.RLock) -> None:
        self._node = node
        self._lock = lock
        for srv_type, name, handler in (
                (SampleDeformations, '~/sample_deformations', self._sample),
                (ForwardKinematics, '~/forward_kinematics', self._forward),
                (DescribeFold, '~/describe_fold', self._describe),
                (SetDeformation, '~/set_deformation', self._set_deformation)):
            node.create_service(srv_type, name, node.requests.guarded(name, srv_type, handler),
                                callback_group=group)

    @staticmethod
    def _draw(fold: SingleVertexFold, count: int, seed: int, method: str,
              signs) -> Deformations:
        if seed < -1:
            raise FoldInputError(f'seed: {seed} must be >= 0, or -1 for a fresh one')
        method = method or 'fast'
        if method not in SERVICE_METHODS:
            raise FoldInputError(f"method: {method!r} is not one of {', '.join(SERVICE_METHODS)}")
        return fold.sample(count, method=method, rng=None if seed == -1 else seed,
                           signs=list(signs) or None)

    def _sample(self, request, response) -> None:
        node = self._node
        if not 1 <= request.count <= MAX_SERVICE_COUNT:
            raise FoldInputError(f'count: {request.count} must be in [1, {MAX_SERVICE_COUNT}]')
        fold = node.fold_of(request.fold)
        budget.check_work('count', request.count * fold.n, MAX_SERVICE_POSES,
                          f'crease poses ({request.count} samples x {fold.n} creases)')
        batch = self._draw(fold, request.count, request.seed, request.method, request.signs)
        response.deformations, response.panel_poses = node.messages(batch)

    def _forward(self, request, response) -> None:
        node = self._node
        fold = node.fold_of(request.fold)
        response.deformation, response.panel_poses = node.message(
            fold.forward(list(request.diagonals), list(request.signs)))

    def _describe(self, request, response) -> None:
        node = self._node
        sheet = node.current.sheet
        if len(request.fold.sector_angles) == 0 and sheet is not None:
            self._describe_sheet(sheet, response)
            return
        fold = node.fold_of(request.fold)
        response.interior_vertices = 1
        response.moves_from_flat = fold.developable and fold.dof > 0
        stretch = fold.stretch
        centre, radius = stretch.chebyshev_center
        response.n = fold.n
        response.degrees_of_freedom = fold.dof
        response.developable = fold.developable
        response.flat_foldable = fold.flat_foldable
        response.assignment = fold.assignment
        response.tree = fold.tree.spec
        response.triangles = fold.tree.triangles.ravel().tolist()
        response.diagonals = fold.tree.diagonals.ravel().tolist()
        response.diagonal_min = stretch.ranges[:, 0].tolist()
        response.diagonal_max = stretch.ranges[:, 1].tolist()
        response.chebyshev_center = centre.tolist()
        response.chebyshev_radius = float(radius)
        response.strata = math.ldexp(1.0, fold.n - 2) if fold.n - 2 < 1024 else math.inf
        response.strata_log2 = fold.n - 2

    @staticmethod
    def _describe_sheet(sheet: Sheet, response) -> None:
        """DescribeFold of the node's pattern of zero or several interior vertices."""
        pattern = sheet.pattern
        dof = sheet.dof
        response.n = sheet.n
        response.faces = sheet.faces
        response.interior_vertices = len(pattern.vertices)
        response.exact_couplings = pattern.exact_couplings
        response.numerical_couplings = pattern.numerical_couplings
        response.crease_edges = pattern.creases.tolist()
        response.assignment = ''.join(pattern.doc.edges_assignment[pattern.creases])
        response.degrees_of_freedom = dof or 0
        response.moves_from_flat = bool(dof)
        response.developable = True
        response.flat_foldable = all(v.fold.flat_foldable for v in pattern.vertices)
        response.tree = 'pattern'
        response.message = (f'{len(pattern.vertices)} interior vertices, {sheet.n} creases, '
                            f'{pattern.exact_couplings} exact and '
                            f'{pattern.numerical_couplings} numerical couplings'
                            + f'; {sheet.lock.summary}' * bool(sheet.lock.summary))

    def _set_deformation(self, request, response) -> None:
        node = self._node
        with self._lock:
            if node.paths.executing:
                raise FoldInputError('set_deformation: a path is executing; cancel '
                                     'execute_path first')
            if node.current.sheet is not None:
                raise FoldInputError(
                    "set_deformation: the node's pattern_file has "
                    f'{len(node.current.sheet.pattern.vertices)} interior vertices; move it '
                    'with plan_path / execute_path')
            fold = node.current.fold
            if request.sample:
                deformation = self._draw(fold, 1, request.seed, request.method,
                                         request.signs)[0]
            else:
                deformation = fold.forward(list(request.diagonals), list(request.signs))
            node.follow(deformation)
        response.deformation, _ = node.message(deformation)
