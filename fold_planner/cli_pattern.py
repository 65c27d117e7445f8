"""``python -m fold_planner pattern info|plan FILE.fold``: FOLD crease patterns.

``info`` describes the interior vertices: for one, its creases (with their FOLD edges),
sector angles, assignment and target fold angles; for several, each vertex and how the
shared creases couple them (exact: ears of both vertices' trees; numerical: one equation
each).  ``plan`` plans a fold path from flat to the file's fold angles (``--goal
target``), to flat, or to ``--goal-fold-angles-deg EDGE:ANGLE,...`` (FOLD edge indices),
and writes the animation as a FOLD file; for several vertices by continuation in every
vertex's DStretch (:mod:`fold_planner.patterns.pattern_motion`).
"""

import json
from typing import List

import numpy as np

from fold_planner.cli_args import (add_motion_arguments, motion_arguments, number,
                                   parse_fold_angles)
from fold_planner.errors import FoldInputError, StoppedPathError
from fold_planner.patterns import pattern_plan
from fold_planner.patterns.coupled import CoupledPattern, TOLERANCE_RANGE
from fold_planner.patterns.crease_pattern import CreasePattern, crease_pattern
from fold_planner.patterns.exact_forest import is_exact
from fold_planner.patterns import pattern_kinematics as pk
from fold_planner.patterns.pattern_motion import motion_animation, plan_motion
from fold_planner.patterns.pattern_sample import sample_pattern
from fold_planner.patterns.pattern_solve import freedom_at_flat
from fold_planner.patterns.vertex_pattern import write_fold
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.tolerances import IK_TOLERANCE, REACHED


def add_parser(sub) -> None:
    """Add the ``pattern`` command to the subparsers ``sub`` of the main parser."""
    pattern = sub.add_parser('pattern',
                             help='FOLD crease patterns (any number of interior vertices)')
    kinds = pattern.add_subparsers(dest='pattern_command', required=True,
                                   parser_class=type(pattern))
    for name, text in (('info', 'describe the interior vertices of a FOLD file'),
                       ('sample', 'draw valid configurations (assignment kept, no penetration)'),
                       ('plan', 'plan a fold path from flat and write it as a FOLD file')):
        cmd = kinds.add_parser(name, help=text)
        cmd.add_argument('file', help='a FOLD file (spec 1.1 or 1.2)')
        cmd.add_argument('--tree', default=None, help="info, plan of one interior vertex: its "
                         "construction tree (default fan:0; with several, each vertex gets "
                         "the tree whose ears are its shared creases)")
        cmd.add_argument('--json', action='store_true', help='machine-readable output (rad)')
    sample = kinds.choices['sample']
    sample.add_argument('--count', type=int, default=1, help='configurations to draw')
    sample.add_argument('--seed', type=int, default=None, help='seed (>= 0; default fresh)')
    plan = kinds.choices['plan']
    plan.add_argument('--goal', choices=('target', 'flat'), default=None,
                      help="'target': the file's edges_foldAngle; 'flat'")
    plan.add_argument('--goal-fold-angles-deg',
                      help="target fold angles of FOLD edges, deg: 'EDGE:ANGLE,...'")
    add_motion_arguments(plan)
    plan.add_argument('--out', help='the animation, a FOLD file (required)')
    plan.add_argument('--png', help='also draw the crease pattern and a few frames of the '
                      'folding to this PNG file (needs matplotlib)')
    for cmd in (sample, plan):
        cmd.add_argument('--tolerance', default=str(IK_TOLERANCE),
                         help='several vertices: largest residual of the equations kept, rad '
                         f'in [{TOLERANCE_RANGE[0]:g}, {TOLERANCE_RANGE[1]:g}] (raise it to '
                         'the rounding of a pattern whose coordinates were rounded)')
    pattern.set_defaults(handler=_run)


def _run(args) -> str:
    doc = pattern_plan.read_document(args.file)
    many = crease_pattern(doc)
    if args.tree is not None and (args.pattern_command == 'sample' or len(many.vertices) != 1):
        raise FoldInputError(f'--tree: chooses the tree of info or plan of a pattern with one '
                             f'interior vertex; this {args.pattern_command} has '
                             f'{len(many.vertices)} (each gets the tree whose ears are its '
                             'shared creases)')
    tree = args.tree or 'fan:0'
    if args.pattern_command == 'sample':
        return _sample(many, args)
    if args.pattern_command == 'info':
        if len(many.vertices) != 1:
            return _info_many(many, args.json)
        return _info(pattern_plan.load(doc, tree), args.json)
    if (args.goal is None) == (args.goal_fold_angles_deg is None):
        raise FoldInputError('goal: give exactly one of --goal target|flat or '
                             '--goal-fold-angles-deg EDGE:ANGLE,...')
    if not args.out:
        raise FoldInputError('--out: give the FOLD file to write the animation to')
    if len(many.vertices) != 1:
        return _plan_many(many, args)
    loaded = pattern_plan.load(doc, tree)
    if args.goal == 'flat':
        goal, wanted = 'flat', FoldAngleGoal(dict.fromkeys(range(loaded.fold.n), 0.0))
    else:
        wanted = loaded.target() if args.goal == 'target' else loaded.edge_goal(
            parse_fold_angles(args.goal_fold_angles_deg, '--goal-fold-angles-deg', True))
        goal = wanted
    result = pattern_plan.plan_pattern(loaded, goal, **motion_arguments(args))
    keep = pattern_plan.frame_points(result.trajectory.positions)
    _write(args, pattern_plan.fold_animation(loaded, result, keep))
    report = pattern_plan.summary(loaded, result, wanted, len(keep))
    if args.json:
        return json.dumps(report)
    return '\n'.join([f"reached: {report['reached']} (largest target error "
                      f"{report['target_error_deg']:.3g} deg)",
                      f"trajectory: {report['points']} points, {report['duration']:.3f} s "
                      f"(time-optimal bound {report['time_optimal_bound']:.3f} s), charts "
                      f"{', '.join(report['charts'])}",
                      f"wrote {args.out}: {report['frames']} frames"])


def _sample(pattern: CreasePattern, args) -> str:
    """``pattern sample``: valid configurations, fold angles by crease (FOLD edge order of
    ``crease_edges``) and their measured closure (m) and coupling residual (rad); ``exact``
    when they were drawn with no equation solving."""
    if args.seed is not None and args.seed < 0:
        raise FoldInputError(f'--seed: {args.seed} must be >= 0')
    states = sample_pattern(pattern, args.count, args.seed, _tolerance(args))
    tree = pk.panel_tree(pattern)
    samples = [{'fold_angles': s.fold_angles[pattern.creases].tolist(),
                'coupling_residual': s.coupling_residual,
                'closure_m': float(pk.closure_residual(
                    pattern, s.fold_angles, tree, *pk.panel_poses(pattern, s.fold_angles, tree)))}
               for s in states]
    report = {'interior_vertices': len(pattern.vertices), 'requested': args.count,
              'exact': is_exact(pattern), 'crease_edges': pattern.creases.tolist(),
              'samples': samples}
    if args.json:
        return json.dumps(report)
    lines = [f'{len(samples)} of {args.count} configurations (assignment kept, no '
             'penetration); fold angles (deg) by FOLD edge ' + ','.join(
                 str(e) for e in pattern.creases)]
    lines += [' '.join(f'{a:+.1f}' for a in np.degrees(s['fold_angles'])) for s in samples]
    return '\n'.join(lines)


def _tolerance(args) -> float:
    """``--tolerance``, checked."""
    tolerance = number(args.tolerance, '--tolerance')
    if not TOLERANCE_RANGE[0] <= tolerance <= TOLERANCE_RANGE[1]:
        raise FoldInputError(f'--tolerance: {args.tolerance} rad is not in '
                             f'[{TOLERANCE_RANGE[0]:g}, {TOLERANCE_RANGE[1]:g}]')
    return tolerance


def _write(args, animation: dict) -> None:
    """Write the animation to ``--out``, and its picture to ``--png`` when asked."""
    write_fold(args.out, animation)
    if args.png:
        from fold_planner.patterns.picture import draw
        draw(animation, args.png)


def _info(loaded, as_json: bool) -> str:
    pattern, fold = loaded.pattern, loaded.fold
    info = {'apex': pattern.apex, 'n': fold.n, 'sector_angles': fold.sector_angles.tolist(),
            'assignment': fold.assignment, 'crease_edges': pattern.crease_edges.tolist(),
            'target_fold_angles': [None if np.isnan(a) else float(a)
                                   for a in pattern.target_fold_angles],
            'flat_edges': pattern.flat_edges, 'closure_error': pattern.closure_error,
            'developable': fold.developable, 'flat_foldable': fold.flat_foldable,
            'interior_vertices': 1, 'exact_couplings': 0, 'numerical_couplings': 0}
    if as_json:
        return json.dumps(info)
    lines: List[str] = [f'interior vertex {pattern.apex}: n = {fold.n} creases, '
                        f'flat-foldable = {fold.flat_foldable}, closure error '
                        f'{pattern.closure_error:.3g} rad (sectors rescaled to 360 deg)',
                        'crease  FOLD edge  assignment  sector after (deg)  target (deg)']
    for i, (edge, letter, alpha, rho) in enumerate(zip(
            pattern.crease_edges, fold.assignment, np.degrees(fold.sector_angles),
            np.degrees(pattern.target_fold_angles))):
        target = '-' if np.isnan(rho) else f'{rho:+.4f}'
        lines.append(f'{i:6d}  {edge:9d}  {letter:>10s}  {alpha:18.4f}  {target:>12s}')
    if pattern.flat_edges:
        lines.append(f'flat facet (F) edges, merged into panels: {pattern.flat_edges}')
    return '\n'.join(lines)


def _info_many(pattern: CreasePattern, as_json: bool) -> str:
    """A pattern of zero or several interior vertices: the vertices and the couplings."""
    vertices = [{'vertex': v.vertex, 'n': v.fold.n, 'crease_edges': v.edges.tolist(),
                 'sector_angles': v.fold.sector_angles.tolist(),
                 'assignment': v.fold.assignment, 'tree': v.fold.tree.label,
                 'closure_error': v.closure_error} for v in pattern.vertices]
    dof, lock = freedom_at_flat(CoupledPattern(pattern))
    info = {'interior_vertices': len(pattern.vertices), 'creases': len(pattern.creases),
            'crease_edges': pattern.creases.tolist(),
            'assignment': ''.join(pattern.doc.edges_assignment[pattern.creases]),
            'shared_creases': pattern.shared.tolist(),
            'exact_couplings': pattern.exact_couplings,
            'numerical_couplings': pattern.numerical_couplings,
            'exact_creases': pattern.shared[pattern.exact].tolist(),
            'dof_at_flat': dof,
            'locked_at_flat': lock.locked or None,
            'stuck_at_flat': [pattern.vertices[k].vertex for k in sorted(lock.stuck)],
            'vertices': vertices}
    if as_json:
        return json.dumps(info)
    lines = [f"{info['interior_vertices']} interior vertices, {info['creases']} creases, "
             f"{len(pattern.shared)} shared: {info['exact_couplings']} exact couplings (ears "
             f"of both vertices' trees), {info['numerical_couplings']} numerical; "
             + (f"{info['dof_at_flat']} degrees of freedom next to flat"
                if info['dof_at_flat'] is not None else 'no configuration found next to flat'),
             'vertex  creases  assignment  tree']
    lines += [f"{v['vertex']:6d}  {v['n']:7d}  {v['assignment']:>10s}  {v['tree']}"
              for v in vertices]
    lines += [f'locked at flat: {lock.locked}'] * bool(lock.locked)
    lines += [f'stuck at flat: {lock.stuck[k]}' for k in sorted(lock.stuck)]
    return '\n'.join(lines)


def _plan_many(pattern: CreasePattern, args) -> str:
    """``pattern plan`` of a pattern with zero or several interior vertices."""
    doc = pattern.doc
    if args.goal == 'flat':
        goal = {}
    elif args.goal == 'target':
        given = [int(e) for e in pattern.creases if np.isfinite(doc.edges_fold_angle[e])]
        if not given:
            raise FoldInputError('goal: the file gives no edges_foldAngle for its creases (in '
                                 'frame 0 or a foldedForm frame)')
        goal = {e: float(doc.edges_fold_angle[e]) for e in given}
    else:
        goal = parse_fold_angles(args.goal_fold_angles_deg, '--goal-fold-angles-deg', True)
    tolerance = _tolerance(args)
    try:
        motion = plan_motion(pattern, goal, **motion_arguments(args), tolerance=tolerance)
    except StoppedPathError as err:
        if err.motion is None:
            raise
        _write(args, motion_animation(pattern, err.motion))
        raise StoppedPathError(f'{err}; the path up to there is written to {args.out}',
                               err.path, err.motion) from None
    _write(args, motion_animation(pattern, motion))
    report = {'reached': motion.target_error <= max(REACHED, tolerance),
              'target_error_deg': float(np.degrees(motion.target_error)),
              'points': len(motion.times), 'frames': len(motion.times),
              'duration': motion.duration, 'time_optimal_bound': motion.time_optimal_bound,
              'interior_vertices': len(pattern.vertices),
              'coupling_residual': motion.coupling_residual,
              'dof_at_end': motion.states[-1].system.freedom(motion.states[-1])}
    if args.json:
        return json.dumps(report)
    return '\n'.join([f"reached: {report['reached']} (largest target error "
                      f"{report['target_error_deg']:.3g} deg)",
                      f"trajectory: {report['points']} points, {report['duration']:.3f} s; "
                      f"{report['dof_at_end']} degrees of freedom at the end",
                      f"wrote {args.out}: {report['frames']} frames"])
