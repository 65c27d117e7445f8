"""``python -m fold_planner loop sample|fk|stretch --planar|--spatial --lengths L0,L1,...``.

Closed chains of links (:mod:`fold_planner.systems.loops`): lengths in m, dihedral angles
in degrees in tables and radians in ``--json``.  The JSON of ``sample`` and ``fk`` gives per
deformation its ``points`` (n x 2 or n x 3, m), ``diagonals`` (m), and ``signs`` (planar) or
``dihedrals`` (spatial, rad).
"""

import json
from typing import List

import numpy as np

from fold_planner.cli_args import floats, parse_signs, signs_text
from fold_planner.cli_stretch import stretch_json, stretch_lines
from fold_planner.errors import FoldInputError
from fold_planner.simplex import sampling
from fold_planner.systems.loops import Loop, LoopDeformations, PlanarLoop, SpatialLoop


def add_parser(sub) -> None:
    """Add the ``loop`` command to the subparsers ``sub`` of the main parser."""
    loop = sub.add_parser('loop', help='planar revolute or spatial spherical-joint loops')
    kinds = loop.add_subparsers(dest='loop_command', required=True, parser_class=type(loop))
    for name, text in (('sample', 'sample deformations'),
                       ('fk', 'forward kinematics of one deformation'),
                       ('stretch', 'DStretch: ranges, Chebyshev centre, A, b')):
        cmd = kinds.add_parser(name, help=text)
        space = cmd.add_mutually_exclusive_group(required=True)
        space.add_argument('--planar', action='store_true', help='revolute joints in a plane')
        space.add_argument('--spatial', action='store_true', help='spherical joints in space')
        cmd.add_argument('--lengths', required=True, help='link lengths, m, comma-separated')
        cmd.add_argument('--tree', default='fan:0',
                         help="construction tree: 'fan:K' or triangles '0,1,2;0,2,3;...'")
        cmd.add_argument('--json', action='store_true', help='machine-readable output')
    sample = kinds.choices['sample']
    sample.add_argument('--count', type=int, default=1)
    sample.add_argument('--seed', type=int, default=None)
    sample.add_argument('--method', default='fast', choices=sampling.METHODS)
    fk = kinds.choices['fk']
    fk.add_argument('--diagonals', help='diagonal lengths, m, comma-separated')
    fk.add_argument('--signs', help='planar: a sign per triangle, e.g. --signs=-,+')
    fk.add_argument('--dihedrals', help='spatial: a dihedral angle per diagonal, rad')
    fk.add_argument('--dihedrals-deg', help='spatial: a dihedral angle per diagonal, deg')
    loop.set_defaults(handler=_run)


def _loop(args) -> Loop:
    cls = PlanarLoop if args.planar else SpatialLoop
    return cls(floats(args.lengths, '--lengths'), args.tree)


def _fk(args, loop: Loop) -> LoopDeformations:
    if args.diagonals is None and loop.dimension:
        raise FoldInputError('--diagonals is required')
    diagonals = floats(args.diagonals or '', '--diagonals')
    if args.planar:
        if args.signs is None or args.dihedrals or args.dihedrals_deg:
            raise FoldInputError('--planar: give --signs (and no dihedrals)')
        return loop.forward([diagonals], [parse_signs(args.signs)])
    if args.signs is not None or (args.dihedrals is None) == (args.dihedrals_deg is None):
        raise FoldInputError('--spatial: give one of --dihedrals or --dihedrals-deg '
                             '(and no --signs)')
    angles = floats(args.dihedrals, '--dihedrals') if args.dihedrals is not None \
        else np.radians(floats(args.dihedrals_deg, '--dihedrals-deg')).tolist()
    return loop.forward([diagonals], [angles])


def loop_json(loop: Loop) -> dict:
    """The ``loop`` object of the JSON output."""
    return {'kind': 'planar' if isinstance(loop, PlanarLoop) else 'spatial',
            'lengths': loop.lengths.tolist(), 'tree': loop.tree.spec,
            'triangles': loop.tree.triangles.tolist(), 'diagonals': loop.tree.diagonals.tolist()}


def deformations_json(batch: LoopDeformations) -> List[dict]:
    """One JSON object per deformation of a batch (shape (count, ...))."""
    name = 'dihedrals' if batch.loop.kind.orientation == 'dihedral' else 'signs'
    return [{'points': p.tolist(), 'diagonals': d.tolist(), name: o.tolist(),
             'singular_triangles': np.flatnonzero(m).tolist()}
            for p, d, o, m in zip(batch.points, batch.diagonals, batch.orientation,
                                  batch.singular)]


def _table(loop: Loop, batch: LoopDeformations) -> List[str]:
    lines = _loop_lines(loop)
    spatial = loop.kind.orientation == 'dihedral'
    for k in range(len(batch.diagonals)):
        orient = batch.orientation[k]
        points = '  '.join('(' + ', '.join(f'{c:.4f}' for c in p) + ')' for p in batch.points[k])
        text = (f'dihedrals (deg) {" ".join(f"{v:9.4f}" for v in np.degrees(orient))}'
                if spatial else 'signs ' + signs_text(orient))
        lines += [f'deformation {k}: {text}  singular triangles '
                  f'{np.flatnonzero(batch.singular[k]).tolist()}',
                  f'  diagonals (m): {" ".join(f"{v:9.4f}" for v in batch.diagonals[k])}',
                  f'  points (m): {points}']
    return lines


def _loop_lines(loop: Loop) -> List[str]:
    kind = 'planar' if isinstance(loop, PlanarLoop) else 'spatial'
    tris = ' '.join('Tri(' + ','.join(map(str, t)) + ')' for t in loop.tree.triangles)
    return [f'{kind} loop: n = {loop.n} links, {loop.dimension} diagonals',
            f'link lengths (m): {" ".join(f"{v:9.4f}" for v in loop.lengths)}',
            f'tree {loop.tree.spec}: {tris}']


def _run(args) -> str:
    loop = _loop(args)
    if args.loop_command == 'stretch':
        if args.json:
            return json.dumps({'loop': loop_json(loop), **stretch_json(loop.stretch)})
        return '\n'.join(_loop_lines(loop) + stretch_lines(loop.stretch, 1.0, 'm'))
    if args.loop_command == 'sample':
        if args.seed is not None and args.seed < 0:
            raise FoldInputError(f'--seed: {args.seed} must be >= 0')
        batch = loop.sample(args.count, method=args.method, rng=args.seed)
    else:
        batch = _fk(args, loop)
    if args.json:
        return json.dumps({'loop': loop_json(loop), 'deformations': deformations_json(batch)})
    return '\n'.join(_table(loop, batch))
