"""The engine's systems in one run: Approach One (tetrahedra) against Approach Two
(spherical triangles) on the same fold, and planar / spatial loops against the vertex fold
of the same size.

Per system, at n = 6 (the paper's fold; loops of the same link count) and n = 1000
(``fan:0``): fast sampling per sample in a batch of 1000 and of one sample (placed: the
time includes the points), and forward kinematics of one deformation (``forward``: checks,
placement).  The issue's target: tetrahedra within 3x of the spherical triangles.
Run alone with ``python bench/systems_bench.py``, or ``run(rng)`` then ``table(results)``.
"""

import json
from typing import Dict, List

import numpy as np

from common import developable_fold, seconds
from fold_planner import PlanarLoop, SingleVertexFold, SpatialLoop, TetrahedralVertexFold
from fold_planner.systems.framework import vertex_framework

BATCH = 1000


def _systems(n: int, rng: np.random.Generator):
    """(label, sample(count), forward of one sample) per system of ``n`` points."""
    fold = (SingleVertexFold(np.radians([45.0, 30, 65, 50, 70, 100])) if n == 6
            else developable_fold(n, rng))
    tetrahedra = TetrahedralVertexFold(fold, rng.uniform(0.5, 2.0, n))
    lengths = rng.uniform(0.5, 2.0, n)
    out = []
    for label, system, get in (
            ('spherical triangles', fold, lambda d: (d.diagonals[0], d.signs[0])),
            ('tetrahedra', tetrahedra, lambda d: (d.squared_diagonals[0], d.signs[0])),
            ('planar loop', PlanarLoop(lengths), lambda d: (d.diagonals[0], d.orientation[0])),
            ('spatial loop', SpatialLoop(lengths),
             lambda d: (d.diagonals[0], d.orientation[0]))):
        out.append((label, system, get))
    return out


def _placed(batch):
    """Make the batch place its points (crease directions or joint positions)."""
    return batch.points if hasattr(batch, 'points') else batch.crease_directions


def run(rng: np.random.Generator) -> Dict[str, List[dict]]:
    """Seconds per sample and per forward call, per system and size; prints progress."""
    rows = []
    for n in (6, 1000):
        for label, system, get in _systems(n, rng):
            _placed(system.sample(2, rng=rng))                  # caches, kernels
            one = get(system.sample(1, rng=rng))
            rows.append({'n': n, 'system': label,
                         'batch_s': seconds(lambda: _placed(system.sample(BATCH, rng=rng)),
                                            repeat=3) / BATCH,
                         'single_s': seconds(lambda: _placed(system.sample(1, rng=rng)), 20),
                         'forward_s': seconds(lambda: _placed(system.forward(*one)), 20)})
        print(f'systems, n = {n} done', flush=True)
    return {'rows': rows, 'framework': framework_rows(rng)}


def framework_rows(rng: np.random.Generator) -> List[dict]:
    """The general tree of tetrahedra (a point set, the spectrahedron's barrier method and
    chords) against Approach One's cone kind on the same fold: construction (phase I and
    analytic centre), exact ranges, and the three figures of :func:`run`."""
    rows = []
    for n in (6, 30, 100):
        fold = (SingleVertexFold(np.radians([45.0, 30, 65, 50, 70, 100])) if n == 6
                else developable_fold(n, rng))
        radii = rng.uniform(0.5, 2.0, n)
        cone = TetrahedralVertexFold(fold, radii)
        row = {'n': n, 'build_s': seconds(lambda: vertex_framework(fold, radii), repeat=3)}
        general = vertex_framework(fold, radii)
        row['ranges_s'] = seconds(lambda: vertex_framework(fold, radii).ranges, 1)
        order = [general.edges.tolist().index([i + 1, k + 1]) for i, k in fold.tree.diagonals]
        row['ranges_miss'] = float(np.abs(general.ranges[order] - cone.stretch.ranges).max())
        for label, system in (('cone', cone), ('general', general)):
            one = system.sample(1, rng=rng)
            squared = one.squared_diagonals if label == 'cone' else one.squared
            row[label + '_batch_s'] = seconds(lambda: system.sample(BATCH, rng=rng).points,
                                              repeat=3) / BATCH
            row[label + '_single_s'] = seconds(lambda: system.sample(1, rng=rng).points, 20)
            row[label + '_forward_s'] = seconds(
                lambda: system.forward(squared[0], one.signs[0]).points, 20)
        rows.append(row)
        print(f'framework, n = {n} done', flush=True)
    return rows


def framework_table(rows: List[dict]) -> str:
    """A markdown table of :func:`framework_rows`."""
    us = 1e6
    lines = ['| n | build | exact ranges (miss against the cone kind) | sample, per sample of '
             '1000 | one sample | forward, one | against the cone kind (batch, one, '
             'forward) |', '|---|---|---|---|---|---|---|']
    for r in rows:
        ratios = ', '.join(f"{r['general_' + k] / r['cone_' + k]:.0f}x"
                           for k in ('batch_s', 'single_s', 'forward_s'))
        lines.append(f"| {r['n']} | {r['build_s'] * 1e3:.0f} ms | {r['ranges_s']:.2f} s "
                     f"({r['ranges_miss']:.1e} m^2) | {r['general_batch_s'] * us:.0f} us | "
                     f"{r['general_single_s'] * us:.0f} us | {r['general_forward_s'] * us:.0f}"
                     f" us | {ratios} |")
    return '\n'.join(lines)


def table(results: Dict[str, List[dict]]) -> str:
    """A markdown table: each system against the spherical triangles of the same n."""
    us = 1e6
    lines = ['| n | system | sample, per sample of 1000 | one sample | forward, one | '
             'against spherical triangles (batch, one, forward) |', '|---|---|---|---|---|---|']
    base = {r['n']: r for r in results['rows'] if r['system'] == 'spherical triangles'}
    for r in results['rows']:
        b = base[r['n']]
        ratios = ', '.join(f"{r[k] / b[k]:.2f}x" for k in ('batch_s', 'single_s', 'forward_s'))
        lines.append(f"| {r['n']} | {r['system']} | {r['batch_s'] * us:.1f} us | "
                     f"{r['single_s'] * us:.0f} us | {r['forward_s'] * us:.0f} us | {ratios} |")
    return '\n'.join(lines)


if __name__ == '__main__':
    figures = run(np.random.default_rng(2026))
    print('\n' + table(figures))
    print('\n' + framework_table(figures['framework']))
    print(json.dumps(figures))
