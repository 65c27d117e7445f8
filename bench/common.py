"""Helpers shared by the benchmarks: random folds and timing."""

import os
import pathlib
import statistics
import subprocess
import sys
import time
from typing import Callable, Tuple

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


def fresh_process(script: str, **env: str) -> Tuple[str, float]:
    """The last line a fresh Python process running ``script`` prints (the package on its
    path, ``env`` added to the environment), and the process's wall time, s."""
    root = str(pathlib.Path(__file__).resolve().parents[1])
    begin = time.perf_counter()
    out = subprocess.run([sys.executable, '-c', script], env=dict(os.environ, PYTHONPATH=root,
                                                                  **env),
                         check=True, stdout=subprocess.PIPE, text=True).stdout
    return out.strip().splitlines()[-1], time.perf_counter() - begin
