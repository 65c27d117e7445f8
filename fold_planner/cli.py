"""Command line: ``python -m fold_planner sample|fk|stretch|plan|pattern|loop``.

Tables for people (angles in degrees, and said so), ``--json`` for tools
(angles in radians).  Bad input exits with status 2 and one line
``error: ...`` on stderr.
"""

import argparse
import json
import sys
from typing import List, Optional, Sequence

import numpy as np

from fold_planner import cli_loop, cli_pattern, DEFAULT_SECTOR_ANGLES_DEG
from fold_planner.cli_args import add_motion_arguments, floats, motion_arguments, \
    parse_fold_angles, parse_signs, signs_text
from fold_planner.cli_stretch import stretch_json, stretch_lines
from fold_planner.errors import FoldInputError
from fold_planner.planning import planner
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.simplex import sampling
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.systems.vertex_tetrahedra import (TetrahedralDeformations,
                                                    TetrahedralVertexFold)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:
        raise FoldInputError(message)


def _angles(args, name: str, default_deg: Optional[Sequence[float]] = None) -> Optional[list]:
    rad, deg = getattr(args, name), getattr(args, name + '_deg')
    flag = '--' + name.replace('_', '-')
    if rad is not None and deg is not None:
        raise FoldInputError(f'{flag} and {flag}-deg: give only one')
    if rad is not None:
        return floats(rad, flag)
    if deg is not None:
        return np.radians(floats(deg, flag + '-deg')).tolist()
    return None if default_deg is None else np.radians(default_deg).tolist()


def _fold(args) -> SingleVertexFold:
    return SingleVertexFold(_angles(args, 'sector_angles', DEFAULT_SECTOR_ANGLES_DEG), args.tree)


def fold_json(fold: SingleVertexFold) -> dict:
    """The ``fold`` object of the JSON output."""
    return {'sector_angles': fold.sector_angles.tolist(),
            'tree': fold.tree.spec,
            'triangles': fold.tree.triangles.tolist(),
            'diagonals': fold.tree.diagonals.tolist(),
            'developable': fold.developable,
            'flat_foldable': fold.flat_foldable}


def deformations_json(batch: Deformations) -> List[dict]:
    """One JSON object per deformation of a batch (shape (count, ...)); Approach One adds
    ``squared_diagonals`` (m^2) and ``points`` (n x 3, m)."""
    out = [{'diagonals': d.tolist(), 'signs': s.tolist(), 'crease_directions': p.tolist(),
            'fold_angles': r.tolist(), 'singular_triangles': np.flatnonzero(m).tolist()}
           for d, s, p, r, m in zip(batch.diagonals, batch.signs, batch.crease_directions,
                                    batch.fold_angles, batch.singular)]
    if isinstance(batch, TetrahedralDeformations):
        for item, squared, points in zip(out, batch.squared_diagonals, batch.points):
            item.update(squared_diagonals=squared.tolist(), points=points.tolist())
    return out


def _deg(values) -> str:
    return ' '.join(f'{v:9.4f}' for v in np.degrees(values))


def _fold_table(fold: SingleVertexFold) -> List[str]:
    tris = ' '.join('Tri(' + ','.join(map(str, t)) + ')' for t in fold.tree.triangles)
    return [f'fold: n = {fold.n}, {fold.dof} dof, {fold.strata_text} strata, '
            f'developable = {fold.developable}, flat-foldable = {fold.flat_foldable}',
            f'sector angles (deg): {_deg(fold.sector_angles)}',
            f'tree {fold.tree.spec}: {tris}']


def _deformation_table(batch: Deformations) -> List[str]:
    lines = []
    rows = zip(batch.diagonals, batch.signs, batch.fold_angles, batch.singular)
    tetrahedra = isinstance(batch, TetrahedralDeformations)
    for k, (d, s, r, m) in enumerate(rows):
        lines += [f'deformation {k}: signs {signs_text(s)}  singular triangles '
                  f'{np.flatnonzero(m).tolist()}',
                  f'  diagonals (deg):   {_deg(d)}']
        if tetrahedra:
            squared = ' '.join(f'{v:9.4f}' for v in batch.squared_diagonals[k])
            lines.append(f'  squared diagonals (m^2): {squared}')
        lines.append(f'  fold angles (deg): {_deg(r)}')
    return lines


def _approach(args, fold: SingleVertexFold) -> Optional[TetrahedralVertexFold]:
    """Approach One of ``--approach tetrahedra`` (with ``--radii``), else None."""
    if args.approach == 'tetrahedra':
        return TetrahedralVertexFold(fold, None if args.radii is None
                                     else floats(args.radii, '--radii'))
    if args.radii is not None:
        raise FoldInputError('--radii: only with --approach tetrahedra')
    return None


def _cmd_sample(args) -> dict:
    fold = _fold(args)
    signs = parse_signs(args.signs) if args.signs is not None else None
    if args.seed is not None and args.seed < 0:
        raise FoldInputError(f'--seed: {args.seed} must be >= 0')
    model = _approach(args, fold) or fold
    batch = model.sample(args.count, method=args.method, rng=args.seed, signs=signs)
    return {'fold': fold, 'batch': batch}


def _cmd_fk(args) -> dict:
    fold = _fold(args)
    tetrahedra = _approach(args, fold)
    diagonals = _angles(args, 'diagonals')
    if args.signs is None:
        raise FoldInputError('--signs is required')
    signs = parse_signs(args.signs)
    if tetrahedra is not None:
        if args.squared_diagonals is None or diagonals is not None:
            raise FoldInputError('--approach tetrahedra: give --squared-diagonals (m^2), not '
                                 '--diagonals')
        squared = floats(args.squared_diagonals, '--squared-diagonals')
        return {'fold': fold, 'batch': tetrahedra.forward([squared], [signs])}
    if args.squared_diagonals is not None:
        raise FoldInputError('--squared-diagonals: only with --approach tetrahedra')
    if diagonals is None:
        raise FoldInputError('--diagonals or --diagonals-deg is required')
    return {'fold': fold, 'batch': fold.forward(diagonals, signs)[None]}


def _cmd_stretch(args) -> dict:
    return {'fold': _fold(args)}


def _given(args, name: str):
    """(diagonals, signs) of ``--NAME-diagonals[-deg]`` and ``--NAME-signs``, or None."""
    diagonals = _angles(args, name + '_diagonals')
    signs = getattr(args, name + '_signs')
    if diagonals is None and signs is None:
        return None
    flag = '--' + name
    if diagonals is None or signs is None:
        raise FoldInputError(f'{flag}-diagonals (or {flag}-diagonals-deg) and {flag}-signs go '
                             'together')
    return diagonals, parse_signs(signs, flag + '-signs')


def _plan_goal(args):
    angles = [(text, flag, deg) for text, flag, deg in (
        (args.goal_fold_angles, '--goal-fold-angles', False),
        (args.goal_fold_angles_deg, '--goal-fold-angles-deg', True)) if text is not None]
    deformation = _given(args, 'goal')
    kinds = [k for k, given in (('--goal flat', args.goal is not None), ('--goal-diagonals',
                                deformation is not None), ('--goal-fold-angles', angles))
             if given]
    if len(kinds) != 1:
        raise FoldInputError('goal: give exactly one of --goal flat, --goal-diagonals[-deg] '
                             'with --goal-signs, or --goal-fold-angles[-deg]'
                             + (f" (got {', '.join(kinds)})" if kinds else ''))
    if args.goal is not None:
        if args.goal != 'flat':
            raise FoldInputError(f"--goal: {args.goal!r} is not 'flat'")
        return 'flat'
    if angles:
        return FoldAngleGoal(parse_fold_angles(*angles[0]))
    return deformation


def _cmd_plan(args) -> dict:
    fold = _fold(args)
    start = _given(args, 'start')
    if start is None:
        raise FoldInputError('start: --start-diagonals[-deg] and --start-signs are required')
    result = planner.plan(fold, start, _plan_goal(args), method=args.method,
                          physical=not args.linkage, **motion_arguments(args))
    return {'fold': fold, 'plan': result}


def plan_json(plan: planner.Plan) -> dict:
    """The JSON object of a plan: waypoints, segments and trajectory (rad, s).

    Waypoints are given in the fold's own tree (at a super-singular waypoint its diagonals
    do not determine it: its crease directions and fold angles do); each segment names
    the tree (chart) it is straight in.
    """
    traj = plan.trajectory
    states = plan.waypoint_states
    return {
        'waypoints': [{'diagonals': d.tolist(), 'signs': s.tolist(), 'singular_triangles': m,
                       'fold_angles': r.tolist(), 'crease_directions': p.tolist()}
                      for d, s, m, r, p in zip(states.diagonals, states.signs,
                                               states.singular_triangles, states.fold_angles,
                                               states.crease_directions)],
        'segments': [{'type': seg.kind, 'tree': seg.chart.tree.spec,
                      'moving_diagonals': list(seg.moving_diagonals),
                      'moving_creases': list(seg.moving_creases)} for seg in plan.segments],
        'trajectory': {'joint_names': list(traj.joint_names), 'points': [
            {'positions': p.tolist(), 'velocities': v.tolist(), 'accelerations': a.tolist(),
             'time_from_start': float(t)} for p, v, a, t in zip(
                traj.positions, traj.velocities, traj.accelerations, traj.time_from_start)]},
        'duration': traj.duration, 'time_optimal_bound': traj.time_optimal_bound,
        'ik_residual': plan.ik_residual}


def _plan_table(plan: planner.Plan) -> List[str]:
    traj = plan.trajectory
    states = plan.waypoint_states
    lines = [f'waypoints (tree {plan.fold.tree.spec}; diagonals and fold angles in deg):']
    lines += [f'  {k}: {_deg(d)}  signs {signs_text(s)}  singular {m}\n'
              f'     fold angles {_deg(r)}' for k, (d, s, m, r) in enumerate(zip(
                  states.diagonals, states.signs, states.singular_triangles,
                  states.fold_angles))]
    lines += ['segments:'] + [f'  {k}: {seg.kind:9s} tree {seg.chart.tree.spec} diagonals '
                              f'{list(seg.moving_diagonals)} creases {list(seg.moving_creases)}'
                              for k, seg in enumerate(plan.segments)]
    ratio = traj.duration / traj.time_optimal_bound if traj.time_optimal_bound else 1.0
    lines.append(f'trajectory: {len(traj.time_from_start)} points, {traj.duration:.3f} s '
                 f'(time-optimal bound {traj.time_optimal_bound:.3f} s, ratio {ratio:.2f})')
    if plan.ik_residual is not None:
        lines.append(f'fold-angle goal residual: {plan.ik_residual:.3g} rad')
    return lines


def _stretch_out(fold: SingleVertexFold, as_json: bool) -> str:
    """The output of ``stretch``: ranges, Chebyshev ball and ``A @ beta <= b``."""
    if as_json:
        return json.dumps({'fold': fold_json(fold), **stretch_json(fold.stretch)})
    return '\n'.join(_fold_table(fold) + stretch_lines(fold.stretch, 180 / np.pi, 'deg'))


def _render(args, out: dict) -> str:
    fold = out['fold']
    if args.command == 'plan':
        if args.json:
            return json.dumps({'fold': fold_json(fold), **plan_json(out['plan'])})
        return '\n'.join(_fold_table(fold) + _plan_table(out['plan']))
    if args.command == 'stretch':
        return _stretch_out(fold, args.json)
    batch = out['batch']
    if args.json:
        return json.dumps({'fold': fold_json(fold), 'deformations': deformations_json(batch)})
    return '\n'.join(_fold_table(fold) + _deformation_table(batch))


def _parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument('--sector-angles', help='sector angles, rad, comma-separated '
                        '(default: the paper\'s 45,30,65,50,70,100 deg vertex)')
    common.add_argument('--sector-angles-deg', help='sector angles, degrees, comma-separated')
    common.add_argument('--tree', default='fan:0',
                        help="construction tree: 'fan:K' or triangles '1,3,5;1,2,3;...'")
    common.add_argument('--json', action='store_true', help='machine-readable output (rad)')
    parser = _Parser(prog='python -m fold_planner',
                     description='Simplex-tree kinematics of single-vertex folds.')
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    sample = sub.add_parser('sample', parents=[common], help='sample deformations')
    sample.add_argument('--count', type=int, default=1)
    sample.add_argument('--seed', type=int, default=None)
    sample.add_argument('--method', default='fast', choices=sampling.METHODS)
    sample.add_argument('--signs', help="fixed signs, e.g. '+,-,-,+' (random by default)")
    fk = sub.add_parser('fk', parents=[common], help='forward kinematics of one deformation')
    fk.add_argument('--diagonals', help='shape parameters, rad, comma-separated')
    fk.add_argument('--diagonals-deg', help='shape parameters, degrees, comma-separated')
    fk.add_argument('--signs',
                    help="orientation signs, e.g. --signs=-,-,-,+ (write = when the first is -)")
    fk.add_argument('--squared-diagonals',
                    help='with --approach tetrahedra: squared diagonal lengths, m^2')
    for cmd in (sample, fk):
        cmd.add_argument('--approach', choices=('triangles', 'tetrahedra'), default='triangles',
                         help='spherical triangles (Approach Two, default) or tetrahedra '
                         '(Approach One: points on the creases, squared diagonal lengths)')
        cmd.add_argument('--radii', help='with --approach tetrahedra: distances of the points '
                         'from the apex, m, comma-separated (default all 1)')
    sub.add_parser('stretch', parents=[common], help='DStretch: ranges, Chebyshev centre, A, b')
    plan = sub.add_parser('plan', parents=[common], help='plan a fold path and its trajectory')
    for end in ('start', 'goal'):
        plan.add_argument(f'--{end}-diagonals', help=f'{end} shape parameters, rad')
        plan.add_argument(f'--{end}-diagonals-deg', help=f'{end} shape parameters, degrees')
        plan.add_argument(f'--{end}-signs', help=f'{end} signs, e.g. --{end}-signs=-,-,-,+')
    plan.add_argument('--goal', help="'flat': the unfolded state of a developable fold")
    plan.add_argument('--goal-fold-angles', help="target fold angles, rad: '2:0.5,3:-0.2'")
    plan.add_argument('--goal-fold-angles-deg', help="target fold angles, deg: '2:30,3:-10'")
    plan.add_argument('--method', default='auto', choices=planner.METHODS)
    add_motion_arguments(plan)
    plan.add_argument('--linkage', action='store_true',
                      help='plan a spherical linkage, as the paper does: creases may pass '
                           '+-180 deg and panels penetrate (default: a paper fold)')
    cli_pattern.add_parser(sub)
    cli_loop.add_parser(sub)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the CLI; returns the exit status (0, or 2 on bad input)."""
    try:
        args = _parser().parse_args(argv)
        if args.command in ('pattern', 'loop'):
            print(args.handler(args))
            return 0
        commands = {'sample': _cmd_sample, 'fk': _cmd_fk, 'stretch': _cmd_stretch,
                    'plan': _cmd_plan}
        print(_render(args, commands[args.command](args)))
    except ValueError as err:
        print(f'error: {_one_line(str(err))}', file=sys.stderr)
        return 2
    except Exception as err:  # noqa: B902 -- a user sees one line, never a traceback
        print(f'error: internal error, please report: {err!r}', file=sys.stderr)
        return 1
    return 0


def _one_line(text: str) -> str:
    """``text`` with every unprintable character (line breaks among them, e.g. in an
    echoed argument) escaped, so that an error is one line."""
    return ''.join(c if c.isprintable() else repr(c)[1:-1] for c in text)
