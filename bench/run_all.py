"""Benchmarks of the solver core against baselines measured in the same run.

Run with ``make bench``.  Prints a table and writes ``bench/results.json``.
Every figure is a ratio to its baseline with the absolute times beside it:

* fast sampler vs the HiGHS LP baseline (``method='lp'``), per valid sample;
* fast sampler vs joint angles: random crease angles closed with
  ``scipy.optimize.least_squares`` on the closure equation (1), analytic Jacobian;
* forward kinematics, one deformation and a batch of 1000;
* path planning vs crease-angle interpolation re-closed by least squares
  (``plan_bench.py``), and flat to classic bases with their assignments (``base_bench.py``);
* fold-angle inverse kinematics against the previous SQP solver (``ik_bench.py``);
* scale: sampling throughput against the core kernels and fold-angle goals at n = 100,
  1000, 2000, and every core operation at the crease cap (``scale_bench.py``);
* the node across processes (``ros_bench.py``);
* the engine's compiled kernels against numpy and the LP sampler at n = 1000, with their
  start-up (``engine_bench.py``), and its systems: Approach One against Approach Two, planar
  and spatial loops (``systems_bench.py``);
* crease patterns with many vertices against a joint-angle Newton solver: closed
  configurations of a Miura-ori of 11x11 cells (441 vertices) and a waterbomb tessellation
  10x10, and flat-to-120-deg plans of Miura-ori of 10x10 and 20x20 panels
  (``pattern_bench.py``).
"""

import json
import pathlib
import subprocess
import sys
import time

import numpy as np

from baselines import close, CLOSED, closure_residual, flat_axes
from common import developable_fold, seconds
from fold_planner import SingleVertexFold
import base_bench
import engine_bench
import ik_bench
import pattern_bench
import plan_bench
import ros_bench
import scale_bench
import systems_bench

SIZES = (10, 100, 1000)
RESULTS = pathlib.Path(__file__).with_name('results.json')


def joint_angle_baseline(fold: SingleVertexFold, trials: int, rng: np.random.Generator):
    """Random crease angles closed by least squares; (success rate, s per valid sample)."""
    axes = flat_axes(fold)
    ok = 0
    start = time.perf_counter()
    for _ in range(trials):
        closed = close(rng.uniform(-np.pi, np.pi, fold.n), axes)
        ok += bool(np.abs(closure_residual(closed, axes)).max() < CLOSED)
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
        rate, per_valid = joint_angle_baseline(fold, {10: 40, 100: 10, 1000: 4}[n], rng)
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
                  f"{r['newton_over_fast_single']:.0f}x")
        print(f"| {r['n']} | {r['fast_single_s'] * us:.0f} us | "
              f"{r['fast_batch_per_sample_s'] * us:.1f} us | {r['lp_per_sample_s'] * 1e3:.2f} ms |"
              f" {r['lp_over_fast_single']:.0f}x, {r['lp_over_fast_batch']:.0f}x | {newton} | "
              f"{r['fk_single_s'] * us:.0f} us | {r['fk_batch_1000_s'] * 1e3:.1f} ms |")
    paths = plan_bench.run(rng)
    print('\n' + plan_bench.table(paths))
    bases = base_bench.run()
    print('\n' + base_bench.table(bases))
    ik = ik_bench.run(rng)
    print('\n' + ik_bench.table(ik))
    scale = scale_bench.run(rng)
    print('\n' + scale_bench.table(scale))
    engine = engine_bench.run(rng)
    print('\n' + engine_bench.table(engine))
    systems = systems_bench.run(rng)
    print('\n' + systems_bench.table(systems))
    print('\n' + systems_bench.framework_table(systems['framework']))
    patterns = pattern_bench.run()
    print('\n' + pattern_bench.table(patterns))
    print('node benchmarks (a fresh process)', flush=True)
    out = subprocess.run([sys.executable, str(pathlib.Path(__file__).with_name('ros_bench.py'))],
                         check=True, stdout=subprocess.PIPE, text=True).stdout
    node = json.loads(out.strip().splitlines()[-1])
    print('\n' + ros_bench.table(node))
    baseline = paths['plan_n6_across']['projection']['median_s']
    print(f"PlanPath round trip against the n = 6 joint-angle baseline: "
          f"{baseline / node['plan_path_n6']['median_s']:.0f}x faster")
    results = {'solver': rows, 'planning': paths, 'bases': bases, 'ik': ik, 'scale': scale,
               'engine': engine, 'systems': systems, 'patterns': patterns, 'node': node}
    RESULTS.write_text(json.dumps(results, indent=2))
    print(f'\nJSON: {RESULTS}')
    print(json.dumps(results))


if __name__ == '__main__':
    main()
