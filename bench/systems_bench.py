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
    return {'rows': rows}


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
    print(json.dumps(figures))
