"""Helpers shared by the benchmarks: random folds and timing."""

import statistics
import time
from typing import Callable

import numpy as np

from fold_planner import SingleVertexFold


def developable_fold(n: int, rng: np.random.Generator) -> SingleVertexFold:
    """A random developable fold with n creases (sector angles summing to 2 pi)."""
    alpha = rng.uniform(0.3, 1.0, n)
    return SingleVertexFold(alpha * 2 * np.pi / alpha.sum())


def seconds(fn: Callable[[], object], repeat: int = 5) -> float:
    """Median wall time of ``fn``, s."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
