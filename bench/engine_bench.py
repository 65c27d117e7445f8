"""Engine kernels: compiled (numba) draws and forward kinematics against numpy, same run.

Folds: ``fan:0`` at n = 1000 with sector angles all ``2 pi / 1000`` and with a random
developable set, and the paper's 45, 30, 65, 50, 70, 100 deg fold (n = 6).

* sampling, per sample, in a batch of 1000 and alone: the numpy fast sampler
  ``sampling.numpy_fast`` (the package's below ``kernels.COMPILED_FROM`` creases; one
  sample of a deep tree goes over a balanced tree), the numpy tree draw ``DStretch.draw``
  pulled to the Chebyshev centre as ``sample_fast`` does, and ``compiled_draws.draw_random``
  (the same, with xoshiro256+ uniforms seeded from the Generator); the HiGHS LP sampler
  ``sampling.sample_lp`` (a few samples at n = 1000);
* forward kinematics (crease directions in the base frame from edge lengths and signs):
  ``kinematics.numpy_crease_directions`` against ``compiled.crease_directions`` (with
  ``compiled.fan_table``), on ``fan:0`` (fan placement) and on a balanced tree of the same
  fold (level placement, as ``sample_fast``'s balanced route uses), one deformation and a
  batch of 1000;
* start-up: a fresh process importing ``compiled`` and calling each kernel once, with an
  empty ``NUMBA_CACHE_DIR`` (cold: every kernel compiles) and again (warm: loaded).

Targets of the issue: at n = 1000, sampling <= 5 us per sample in a batch of 1000 and
>= 3000x the LP sampler, <= 50 us for one sample, FK of one deformation <= 60 us; at n = 6
nothing slower than today.  Run alone with ``python bench/engine_bench.py``, or
``run(rng)`` then ``table(results)``.
"""

import json
import tempfile
from typing import Callable, Dict, List

import numpy as np

from common import developable_fold, fresh_process, seconds
from fold_planner.simplex import compiled, compiled_draws, kinematics, sampling
from fold_planner.simplex.construction_tree import make_tree
from fold_planner.simplex.stretch import DStretch

BATCH = 1000
#: LP samples timed per fold size (one HiGHS solve each).
LP_SAMPLES = {1000: 3, 6: 50}
#: Calls timed per figure of a single sample or deformation, per fold size.
CALLS = {1000: 20, 6: 500}

#: Imports ``compiled`` and calls each kernel once; prints the seconds as JSON.
STARTUP = '''
import json, time
start = time.perf_counter()
from fold_planner.simplex import compiled, compiled_draws
imported = time.perf_counter()
import numpy as np
from fold_planner.simplex.construction_tree import make_tree
from fold_planner.simplex.stretch import DStretch
stretch = DStretch(np.radians([45.0, 30, 65, 50, 70, 100]), make_tree('fan:0', 6))
arrays = compiled.tree_arrays(stretch.tree)
args = (stretch.sector_angles, stretch.below, arrays.root_edge, arrays.parent, arrays.children)
rng = np.random.default_rng(0)
lengths = stretch.lengths(stretch.draw(rng.random((9, 4))))
signs = np.ones((4, 4), dtype=np.int8)
calls = {
    'draw_levels': lambda: compiled_draws.draw_levels(*args, rng.random((9, 4))),
    'draw_random': lambda: compiled_draws.draw_random(*args, 4, compiled_draws.seeded(rng),
                                                np.zeros(3), True),
    'fan FK': lambda: compiled.crease_directions(arrays, lengths, signs),
    'level FK': lambda: compiled.crease_directions(arrays._replace(fan=None), lengths, signs)}
out = {'import_s': imported - start}
for name, call in calls.items():
    begin = time.perf_counter()
    call()
    out[name + '_s'] = time.perf_counter() - begin
out['total_s'] = time.perf_counter() - start
print(json.dumps(out))
'''


def per_call(fn: Callable[[], object], calls: int) -> float:
    """Median over 5 runs of the wall time per call of ``calls`` calls of ``fn``, s."""
    return seconds(lambda: [fn() for _ in range(calls)]) / calls


def _folds(rng: np.random.Generator):
    """(label, sector angles) of the benchmarked folds, rad."""
    return (('1000, 2 pi / 1000', np.full(1000, 2 * np.pi / 1000)),
            ('1000, random developable', developable_fold(1000, rng).sector_angles),
            ('6, paper', np.radians([45.0, 30, 65, 50, 70, 100])))


def sampling_row(stretch: DStretch, rng: np.random.Generator) -> Dict[str, float]:
    """Seconds per sample of each sampler, in a batch of ``BATCH`` and alone."""
    n, tree = stretch.tree.n, stretch.tree
    centre = stretch.chebyshev_center[0]
    arrays = compiled.tree_arrays(tree)
    args = (stretch.sector_angles, stretch.below, arrays.root_edge, arrays.parent,
            arrays.children)
    samplers = {
        'today': lambda count: sampling.numpy_fast(stretch, count, rng),
        'numpy_tree': lambda count: centre + rng.random((count, 1)) * (
            stretch.draw(rng.random((2 * n - 3, count))) - centre),
        'compiled': lambda count: compiled_draws.draw_random(
            *args, count, compiled_draws.seeded(rng), centre, True)}
    row = {}
    for name, draw in samplers.items():
        draw(2)                                                    # compile, caches
        row[name + '_batch_s'] = seconds(lambda: draw(BATCH)) / BATCH
        row[name + '_single_s'] = per_call(lambda: draw(1), CALLS[n])
    count = LP_SAMPLES[n]
    row['lp_s'] = seconds(lambda: sampling.sample_lp(stretch, count, rng), repeat=1) / count
    return row


def kinematics_row(stretch: DStretch, rng: np.random.Generator) -> Dict[str, float]:
    """Seconds of FK by fan placement (``stretch.tree``) and by level placement (its
    balanced tree), one deformation and a batch of ``BATCH``; the largest difference
    between the numpy and the compiled crease directions."""
    row = {}
    for kind, own in (('fan', stretch), ('level', stretch.balanced)):
        tree, n = own.tree, own.tree.n
        arrays, table = compiled.tree_arrays(tree), compiled.fan_table(own.sector_angles)
        lengths = own.lengths(sampling.numpy_fast(own, BATCH, rng))
        signs = rng.choice(np.array([-1, 1], dtype=np.int8), size=(BATCH, n - 2))
        sides = {'numpy': lambda lens, sgn: kinematics.numpy_crease_directions(tree, lens, sgn),
                 'compiled': lambda lens, sgn: compiled.crease_directions(arrays, lens, sgn, 0,
                                                                          table)}
        one = lengths[0].copy(), signs[0].copy()      # own arrays, as one deformation has
        for side, fk in sides.items():
            fk(lengths[:2], signs[:2])                             # compile
            row[f'{kind}_{side}_one_s'] = per_call(lambda: fk(*one), CALLS[n])
            row[f'{kind}_{side}_batch_s'] = seconds(lambda: fk(lengths, signs), repeat=3)
        row[kind + '_difference'] = float(np.abs(sides['numpy'](lengths, signs)
                                                 - sides['compiled'](lengths, signs)).max())
    return row


def startup() -> Dict[str, Dict[str, float]]:
    """Start-up seconds of a fresh process, cold and warm numba cache."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        for state in ('cold', 'warm'):
            line, wall = fresh_process(STARTUP, NUMBA_CACHE_DIR=cache)
            out[state] = dict(json.loads(line), process_s=wall)
    return out


def run(rng: np.random.Generator) -> Dict[str, object]:
    """Every figure of the table (seconds); prints progress."""
    rows = []
    for label, alpha in _folds(rng):
        stretch = DStretch(alpha, make_tree('fan:0', len(alpha)))
        rows.append(dict(label=label, n=len(alpha), **sampling_row(stretch, rng),
                         **kinematics_row(stretch, rng)))
        print(f'{label} done', flush=True)
    return {'folds': rows, 'startup': startup()}


def _verdict(value: float, target: float, unit: float = 1e6) -> str:
    """``met`` or how far ``value`` (s) is over ``target`` (s)."""
    if value <= target:
        return 'met'
    return f'missed by {(value - target) * unit:.1f} us ({value / target:.2f}x)'


def table(results: Dict[str, object]) -> str:
    """Markdown tables of ``run``'s figures."""
    us = 1e6
    lines: List[str] = [
        '| n, sectors (fan:0) | operation | numpy today | compiled | numpy / compiled | '
        'target |', '|---|---|---|---|---|---|']
    for r in results['folds']:
        big = r['n'] == 1000

        def add(name: str, old: float, new: float, target: str = '') -> None:
            lines.append(f"| {r['label']} | {name} | {old * us:.1f} us | {new * us:.1f} us | "
                         f'{old / new:.1f}x | {target} |')

        def versus(new: float, absolute: float, old: float) -> str:
            return _verdict(new, absolute) if big else 'not slower: ' + _verdict(new, old)
        batch, single = r['compiled_batch_s'], r['compiled_single_s']
        add('sample, per sample of 1000 (numpy_fast)', r['today_batch_s'], batch,
            versus(batch, 5e-6, r['today_batch_s']))
        add('sample, per sample of 1000 (numpy tree draw)', r['numpy_tree_batch_s'], batch)
        add('sample, one (numpy_fast)', r['today_single_s'], single,
            versus(single, 50e-6, r['today_single_s']))
        add('sample, one (numpy tree draw)', r['numpy_tree_single_s'], single)
        lp = r['lp_s'] / batch
        lines.append(f"| {r['label']} | HiGHS LP sampler, per sample | {r['lp_s'] * 1e3:.2f} ms"
                     f" | {batch * us:.1f} us | {lp:.0f}x | "
                     f"{('>= 3000x: ' + ('met' if lp >= 3000 else 'missed')) if big else ''} |")
        for kind in ('fan', 'level'):
            one = (r[f'{kind}_numpy_one_s'], r[f'{kind}_compiled_one_s'])
            add(f'FK, {kind} placement, one deformation', *one,
                versus(one[1], 60e-6, one[0]) if kind == 'fan' or not big else '')
            many = (r[f'{kind}_numpy_batch_s'] / BATCH, r[f'{kind}_compiled_batch_s'] / BATCH)
            add(f'FK, {kind} placement, per deformation of 1000', *many,
                ('' if big else versus(many[1], 0.0, many[0]) + '; ')
                + f"max difference {r[kind + '_difference']:.1e}")
    lines += ['', '| start-up, fresh process | import compiled | draw_levels | draw_random | '
              'fan FK | level FK | process wall |', '|---|---|---|---|---|---|---|']
    for state, s in results['startup'].items():
        lines.append(f"| {state} numba cache | {s['import_s']:.2f} s | {s['draw_levels_s']:.2f} s"
                     f" | {s['draw_random_s']:.2f} s | {s['fan FK_s']:.2f} s | "
                     f"{s['level FK_s']:.2f} s | {s['process_s']:.2f} s |")
    return '\n'.join(lines)


if __name__ == '__main__':
    figures = run(np.random.default_rng(2026))
    print('\n' + table(figures))
    print(json.dumps(figures))
