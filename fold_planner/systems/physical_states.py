"""Physical states of a fold: the assignment kept and no two panels penetrating."""

import numpy as np

from fold_planner.patterns.collision import arc_crossings
from fold_planner.systems.assignment import respects
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import TOLERANCE

#: Samples drawn in one batch when looking for a physical one.
SAMPLE_BATCH = 64


def physical(batch: Deformations) -> np.ndarray:
    """Which deformations of a batch (count,) keep the assignment and do not penetrate."""
    keep = respects(batch.fold_angles, batch.fold.assignment, TOLERANCE)
    return keep & ~arc_crossings(batch.crease_directions, TOLERANCE)


def physical_sample(fold: SingleVertexFold, rng=None) -> Deformations:
    """One sampled deformation that is physical, or the flat state when none is found.

    Draws ``SAMPLE_BATCH`` samples (seeded by ``rng``) and returns the first physical one;
    a developable fold falls back to its flat state, any other to the first sample.
    """
    batch = fold.sample(SAMPLE_BATCH, rng=rng)
    good = np.flatnonzero(physical(batch))
    if good.size:
        return batch[int(good[0])]
    return fold.flat() if fold.developable else batch[0]
