"""Benchmarks of the solver core against baselines measured in the same run.

Run with ``make bench``.  Prints a table and writes ``bench/results.json``.
Every figure is a ratio to its baseline with the absolute times beside it:

* fast sampler vs the HiGHS LP baseline (``method='lp'``), per valid sample;
* fast sampler vs joint angles: random crease angles closed with
  ``scipy.optimize.least_squares`` on the closure equation (1);
* forward kinematics, one deformation and a batch of 1000;
* the node across processes (``ros_bench.py``).
"""

import json
import pathlib
import statistics
import time
from typing import Callable

import numpy as np
import scipy.optimize
from scipy.spatial.transform import Rotation

from fold_planner import SingleVertexFold
import ros_bench

SIZES = (10, 100, 1000)
RESULTS = pathlib.Path(__file__).with_name('results.json')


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


def closure_residual(angles: np.ndarray, flat_axes: np.ndarray) -> np.ndarray:
    """Equation (1): ``prod_i R(u_i, rho_i) - I`` flattened, shape (9,)."""
    rotations = Rotation.from_rotvec(flat_axes * angles[:, None]).as_matrix()
    product = np.eye(3)
    for r in rotations:
        product = product @ r
    return (product - np.eye(3)).ravel()


def joint_angle_baseline(fold: SingleVertexFold, trials: int, rng: np.random.Generator):
    """Random crease angles closed by least squares; (success rate, s per valid sample)."""
    c = np.concatenate([[0.0], np.cumsum(fold.sector_angles)[:-1]])
    axes = np.stack([np.cos(c), np.sin(c), np.zeros_like(c)], axis=-1)
    ok = 0
    start = time.perf_counter()
    for _ in range(trials):
        res = scipy.optimize.least_squares(closure_residual, rng.uniform(-np.pi, np.pi, fold.n),
                                           args=(axes,), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        ok += bool(np.abs(closure_residual(res.x, axes)).max() < 1e-9)
    elapsed = time.perf_counter() - start
    return ok / trials, elapsed / max(ok, 1)


def main() -> None:
    rng = np.random.default_rng(2026)
    rows = []
    for n in SIZES:
        fold = developable_fold(n, rng)
        fold.sample(2, rng=rng)                      # build caches (Chebyshev centre, trees)
        fast_1 = seconds(lambda: fold.sample(1, rng=rng), repeat=50)
        fast_batch = seconds(lambda: fold.sample(1000, rng=rng)) / 1000
        lp_count = {10: 50, 100: 10, 1000: 3}[n]
        lp = seconds(lambda: fold.sample(lp_count, method='lp', rng=rng), repeat=1) / lp_count
        one = fold.sample(1, rng=rng)[0]
        batch = fold.sample(1000, rng=rng)
        fk_1 = seconds(lambda: fold.forward(one.diagonals, one.signs).crease_directions, 50)
        fk_batch = seconds(lambda: fold.forward(batch.diagonals, batch.signs).crease_directions)
        row = {'n': n, 'fast_single_s': fast_1, 'fast_batch_per_sample_s': fast_batch,
               'lp_per_sample_s': lp, 'lp_over_fast_single': lp / fast_1,
               'lp_over_fast_batch': lp / fast_batch, 'fk_single_s': fk_1,
               'fk_batch_1000_s': fk_batch}
        if n <= 100:
            rate, per_valid = joint_angle_baseline(fold, {10: 40, 100: 4}[n], rng)
            row.update(newton_success_rate=rate, newton_per_valid_s=per_valid,
                       newton_over_fast_single=per_valid / fast_1)
        rows.append(row)
        print(f'n = {n} done', flush=True)
    us = 1e6
    print('\n| n | fast, 1 sample | fast, per sample of 1000 | HiGHS LP per sample | '
          'LP / fast (1, batch) | joint-angle least_squares per valid sample (success) | '
          'least_squares / fast | FK 1 | FK 1000 |')
    print('|---|---|---|---|---|---|---|---|---|')
    for r in rows:
        newton = (f"{r['newton_per_valid_s'] * 1e3:.1f} ms ({r['newton_success_rate']:.0%}) | "
                  f"{r['newton_over_fast_single']:.0f}x" if 'newton_per_valid_s' in r
                  else 'not run (too slow) | -')
        print(f"| {r['n']} | {r['fast_single_s'] * us:.0f} us | "
              f"{r['fast_batch_per_sample_s'] * us:.1f} us | {r['lp_per_sample_s'] * 1e3:.2f} ms |"
              f" {r['lp_over_fast_single']:.0f}x, {r['lp_over_fast_batch']:.0f}x | {newton} | "
              f"{r['fk_single_s'] * us:.0f} us | {r['fk_batch_1000_s'] * 1e3:.1f} ms |")
    node = ros_bench.run()
    print('\n' + ros_bench.table(node))
    results = {'solver': rows, 'node': node}
    RESULTS.write_text(json.dumps(results, indent=2))
    print(f'\nJSON: {RESULTS}')
    print(json.dumps(results))


if __name__ == '__main__':
    main()
