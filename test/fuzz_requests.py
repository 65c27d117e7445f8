"""Hypothesis strategies of requests to ``fold_planner_node``, and the same as command lines.

They mix requests that must succeed (a valid fold, values inside DStretch), boundary and
adversarial values (NaN, inf, 0, negative, pi, beyond pi, +-1e300, wrong lengths, garbage
strings, sizes beyond the budgets: rare).  Strategies that need DStretch or deformations
of a fold take the node's answers and are drawn inside the test (``st.data()``).
"""

from dataclasses import dataclass
import json
import math
import re
from typing import List, Optional, Sequence, Tuple

from hypothesis import strategies as st

from fold_planner import budget
from fold_planner_interfaces.msg import Deformation, FoldGoal, FoldSpec

PI = math.pi
#: The fold the fuzzed node is started with (its sector_angles parameter) and the CLI's
#: default fold: the paper's vertex, rad; both over the tree fan:0.
NODE_SECTOR_ANGLES = tuple(math.radians(a) for a in (45, 30, 65, 50, 70, 100))
#: Floats that break naive code.
SPECIAL = (math.nan, math.inf, -math.inf, 0.0, -0.0, -1.0, 5e-324, 1e-300, -1e-300, 1e-9, PI,
           -PI, 2 * PI, 1e300, -1e300)
UINT32_MAX, INT64_MIN, INT64_MAX = 2 ** 32 - 1, -2 ** 63, 2 ** 63 - 1
#: The fuzzed node's max_velocity and max_acceleration parameters (rad/s, rad/s^2).
NODE_LIMITS = {'max_velocity': 1.5, 'max_acceleration': 4.0}
#: Fold kinds, weighted: most requests use the node's own fold or a valid one.
_FOLD_KINDS = ('node',) * 8 + ('clean',) * 6 + ('symmetric',) * 2 + ('adversarial',) * 3 \
    + ('large',)
#: Huge fold sizes: just over the crease budget, and far over it.
LARGE_N = (budget.MAX_CREASES + 1, 100_000)
_GARBAGE_TREES = ('fan:', 'fan:x', 'fan:-1', 'fan:0:1', 'FAN:0', ' fan:0 ', 'fan:' + '9' * 30,
                  '0,1,2', '0,1,2;0,1,2', '0,1', ';;;', 'a,b,c', '0,1,2;2,3,0;' * 3,
                  '-1,0,1', '0,1,99999999999999999999', 'fan:1;0,1,2', '\u00e9')


@dataclass(frozen=True)
class Fold:
    """A fold as requested: sector angles (rad; empty: the node's fold), tree, triangles.

    ``clean``: built valid, so that a request on it that is otherwise valid must succeed.
    """

    sector_angles: Tuple[float, ...]
    tree: str = ''
    triangles: Tuple[int, ...] = ()
    clean: bool = False

    @property
    def angles(self) -> Tuple[float, ...]:
        """The sector angles the node uses, rad."""
        return self.sector_angles or NODE_SECTOR_ANGLES

    @property
    def own(self) -> bool:
        """Whether this is the node's own fold (an empty FoldSpec)."""
        return not self.sector_angles

    n = property(lambda self: len(self.angles))

    def msg(self) -> FoldSpec:
        return FoldSpec(sector_angles=list(self.sector_angles), tree=self.tree,
                        triangles=list(self.triangles))

    def _repr_pretty_(self, printer, cycle) -> None:    # hypothesis' reports: 10^5 angles
        printer.text(f'Fold({compact(self.sector_angles)}, {self.tree!r}, '
                     f'{compact(self.triangles)}, clean={self.clean})')


def compact(value, limit: int = 8) -> str:
    """A short repr of a request: a ROS message's fields other than the defaults, long
    lists cut."""
    if hasattr(value, 'get_fields_and_field_types'):
        blank = type(value)()
        parts = [f'{name}={compact(getattr(value, name))}'
                 for name in value.get_fields_and_field_types()
                 if compact(getattr(value, name)) != compact(getattr(blank, name))]
        return f"{type(value).__name__}({', '.join(parts)})"
    if not isinstance(value, (str, bytes)) and hasattr(value, '__len__'):
        more = f', ... {len(value)} in all' if len(value) > limit else ''
        return '[' + ', '.join(compact(v) for v in list(value)[:limit]) + more + ']'
    return repr(value)


@st.composite
def triangulations(draw, n: int) -> List[Tuple[int, int, int]]:
    """A random triangulation of the n-gon: ears clipped in a drawn order."""
    ring, tris = list(range(n)), []
    while len(ring) > 3:
        k = draw(st.integers(0, len(ring) - 1))
        tris.append(tuple(sorted((ring[k - 1], ring[k], ring[(k + 1) % len(ring)]))))
        ring.pop(k)
    return tris + [tuple(ring)]


def tree_text(tris: Sequence[Tuple[int, int, int]]) -> str:
    return ';'.join(','.join(map(str, t)) for t in tris)


@st.composite
def clean_angles(draw, n: int) -> Tuple[float, ...]:
    """Sector angles (rad) of a valid vertex: developable (sum 2 pi) or conical, each in
    (0, pi) and below the sum of the others by a margin (else equal sectors)."""
    weights = draw(st.lists(st.floats(0.3, 1.0), min_size=n, max_size=n))
    total = 2 * PI if draw(st.booleans()) else draw(st.floats(0.5, 1.9)) * PI
    alpha = [w * total / sum(weights) for w in weights]
    if all(a < PI - 0.05 and a < total - a - 0.05 for a in alpha):
        return tuple(alpha)
    return (total / n,) * n


@st.composite
def trees(draw, n: int, garbage: bool = True) -> Tuple[str, Tuple[int, ...], bool]:
    """(tree, triangles, valid) for an n-crease fold."""
    kind = draw(st.sampled_from(('empty',) * 3 + ('fan', 'string', 'triangles')
                                + (('garbage', 'bad_triangles') if garbage else ())))
    if kind == 'empty':
        return '', (), True
    if kind == 'fan':
        return f'fan:{draw(st.integers(0, n - 1))}', (), True
    if kind in ('string', 'triangles'):
        tris = draw(triangulations(n))
        if kind == 'string':
            return tree_text(tris), (), True
        return draw(st.sampled_from(('', 'garbage'))), tuple(v for t in tris for v in t), True
    if kind == 'garbage':
        return draw(st.sampled_from(_GARBAGE_TREES + (f'fan:{n}',)) | st.text(max_size=20)), \
            (), False
    flat = [v for t in draw(triangulations(n)) for v in t]
    k = draw(st.integers(0, len(flat) - 1))
    flat[k] = draw(st.sampled_from((n, UINT32_MAX, flat[(k + 1) % len(flat)])))
    return '', tuple(flat[:draw(st.sampled_from((len(flat), len(flat) - 1)))]), False


def float_values() -> st.SearchStrategy:
    """Any float, special values often."""
    return st.sampled_from(SPECIAL) | st.floats(allow_nan=True, allow_infinity=True)


@st.composite
def adversarial_angles(draw) -> Tuple[float, ...]:
    """Sector angles that are invalid or on a boundary."""
    kind = draw(st.sampled_from(('corrupt', 'short', 'random', 'edge')))
    if kind == 'corrupt':
        alpha = list(draw(clean_angles(draw(st.integers(3, 8)))))
        alpha[draw(st.integers(0, len(alpha) - 1))] = draw(float_values())
        return tuple(alpha)
    if kind == 'short':
        return tuple(draw(st.lists(st.floats(0.1, 3.0), min_size=1, max_size=2)))
    if kind == 'random':
        return tuple(draw(st.lists(float_values(), min_size=1, max_size=8)))
    near_pi = (PI - 1e-12, PI - 1e-7, PI - 1e-3, 2.0, 1e-12, 1e-7, 1e-3)
    return tuple(draw(st.lists(st.sampled_from(near_pi), min_size=3, max_size=6)))


@st.composite
def folds(draw, large: bool = True) -> Fold:
    """A fold: the node's (with ignored trees), valid, symmetric, adversarial or huge."""
    kind = draw(st.sampled_from(_FOLD_KINDS if large else _FOLD_KINDS[:-1]))
    if kind == 'node':
        tree, tris, _ = draw(trees(6))               # ignored for the node's fold
        return Fold((), tree, tris, clean=True)
    if kind == 'large':
        n = draw(st.sampled_from(LARGE_N))
        return Fold((2 * PI / n,) * n)
    if kind == 'adversarial':
        alpha = draw(adversarial_angles())
        tree, tris, _ = draw(trees(len(alpha))) if len(alpha) >= 3 else ('', (), False)
        return Fold(alpha, tree, tris)
    if kind == 'symmetric':
        n = draw(st.sampled_from((3, 4, 5, 6, 8, 12, 24)))
        alpha = (2 * PI / n * draw(st.sampled_from((1.0, 0.9, 0.5, 1.1))),) * n
    else:
        n = draw(st.sampled_from((3, 4, 4, 5, 5, 6, 6, 7, 8, 9, 10, 12, 16, 30)))
        alpha = draw(clean_angles(n))
    tree, tris, valid = draw(trees(n))
    clean = valid and alpha[0] < PI and sum(alpha) <= 2 * PI + 1e-9
    return Fold(alpha, tree, tris, clean)


def signs_for(count: int) -> st.SearchStrategy:
    """(signs, valid): +-1 of the right length mostly, else with 0, out of range (int8) or
    of a wrong length."""
    valid = st.lists(st.sampled_from((-1, 1)), min_size=count, max_size=count)
    zeros = st.lists(st.sampled_from((-1, 0, 1)), min_size=count, max_size=count)
    wrong = st.lists(st.sampled_from((-1, 1)), max_size=count + 2).filter(
        lambda s: len(s) != count)
    odd = st.lists(st.integers(-128, 127), min_size=count, max_size=count)
    return st.one_of(valid.map(lambda s: (s, True)), valid.map(lambda s: (s, True)),
                     *(x.map(lambda s: (s, False)) for x in (zeros, wrong, odd)))


def diagonals_for(describe, n: int) -> st.SearchStrategy:
    """(diagonals, inside): inside DStretch (its Chebyshev ball, from a DescribeFold answer;
    None or a refusal: none), on its bounds, special values or of a wrong length."""
    m = max(n - 3, 0)
    outside = [st.lists(float_values(), min_size=m, max_size=m),
               st.lists(st.floats(0, PI), max_size=m + 2).filter(lambda d: len(d) != m)]
    options = [x.map(lambda d: (d, False)) for x in outside]
    if describe is not None and describe.success and len(describe.chebyshev_center) == m:
        centre, radius = list(describe.chebyshev_center), describe.chebyshev_radius
        inside = st.lists(st.floats(-0.7, 0.7), min_size=m, max_size=m).map(
            lambda u: ([c + radius * v / math.sqrt(max(m, 1)) for c, v in zip(centre, u)],
                       True))
        bounds = st.lists(st.booleans(), min_size=m, max_size=m).map(
            lambda up: ([hi if u else lo for u, lo, hi in zip(
                up, describe.diagonal_min, describe.diagonal_max)], False))
        options = [st.just((centre, True)), inside, inside, inside, bounds] + options
    return st.one_of(options)


def counts() -> st.SearchStrategy:
    """SampleDeformations counts (uint32): small mostly, 0, the cap, beyond it."""
    return st.sampled_from((1, 1, 1, 2, 3, 5, 8, 20, 1, 2, 0, 200, 10_001, UINT32_MAX))


def seeds() -> st.SearchStrategy:
    """int64 seeds: -1 (fresh) and the edges of the range."""
    return st.sampled_from((0, 1, 7, -1, -2, INT64_MIN, INT64_MAX)) | st.integers(0, 2 ** 31)


def methods(valid: Sequence[str], sane: bool = False) -> st.SearchStrategy:
    """A method name: valid ones or empty (the default) when ``sane``, else garbage too."""
    garbage = () if sane else ('FAST', ' fast', 'lp', 'newton', '\u00e9', 'x' * 300)
    return st.sampled_from(tuple(valid) + ('',) * 2 + garbage)


def limits(n: int, sane: bool = False) -> st.SearchStrategy:
    """max_velocity / max_acceleration: empty (the node's), one value or n; unless ``sane``
    also wrong lengths and extreme or invalid values."""
    value = st.sampled_from((1.0, 2.0, 5.0, 50.0) + (() if sane else (
        1e-300, 1e300, math.nan, math.inf, 0.0, -1.0, 1e-7, 1e7)))
    wrong = () if sane else (st.lists(value, min_size=0, max_size=n + 2),)
    return st.one_of(st.just([]), st.just([]), value.map(lambda v: [v]),
                     value.map(lambda v: [v] * n), *wrong)


def resolutions(sane: bool = False) -> st.SearchStrategy:
    """Resolution: 0 (the default) often, usual values; unless ``sane`` invalid ones too."""
    return st.sampled_from((0.0, 0.0, 0.0, 0.02, 0.05) + (() if sane else (
        0.5, -1.0, 1e-9, 1e-6, 10.0, math.nan, math.inf, -math.inf)))


def expected_tree(fold: Fold) -> Tuple[Optional[Tuple[int, ...]], Optional[int]]:
    """(triangles, fan anchor) the node must use for a fold, where the request says."""
    if fold.own:
        return None, 0                              # the node's tree: fan:0
    if fold.triangles:
        return fold.triangles, None
    match = re.fullmatch(r'fan(?::(\d+))?', fold.tree.strip())
    if match or not fold.tree:
        return None, int(match.group(1) or 0) if match else 0
    try:
        return tuple(int(v) for v in re.split('[,;]', fold.tree) if v), None
    except ValueError:
        return None, None


@st.composite
def goals(draw, n: int, known: Sequence[Deformation], sane: bool = False) -> FoldGoal:
    """FoldGoals: a known deformation, flat, fold angles (distinct creases in range, angles
    in [-pi, pi]) or, unless ``sane``, garbage diagonals and signs, creases out of range or
    repeated, angles NaN, +-1e300, beyond pi, 'target' and unknown types."""
    kind = draw(st.sampled_from(('deformation', 'flat', 'fold_angles', 'fold_angles') + (
        () if sane else ('deformation', 'fold_angles', 'target', 'garbage'))))
    if kind == 'deformation':
        if known and (sane or draw(st.booleans())):
            return FoldGoal(type='deformation', deformation=draw(st.sampled_from(known)))
        return FoldGoal(type='deformation', deformation=Deformation(
            diagonals=draw(st.lists(float_values(), max_size=n)),
            signs=draw(signs_for(max(n - 2, 1)))[0]))
    if kind in ('flat', 'target'):
        return FoldGoal(type=kind)
    if kind == 'garbage':
        return FoldGoal(type=draw(st.sampled_from(('', 'FLAT', 'folded', 'fold angles'))))
    k = min(n, draw(st.sampled_from((1, 1, 1, 2) if sane else (0, 1, 2, 3, 4))))
    creases = st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True)
    angle = st.floats(-PI, PI) | st.sampled_from((PI, -PI, 0.0))
    if not sane:
        creases |= st.lists(st.sampled_from((0, 1, n - 1, n, UINT32_MAX)), max_size=3)
        angle |= st.sampled_from((math.nan, 1e300, -1e300, math.inf, 3.5, -7.0))
    creases = draw(creases)
    size = draw(st.sampled_from((len(creases),) * 4 + (() if sane else (len(creases) + 1,))))
    return FoldGoal(type='fold_angles', creases=creases,
                    fold_angles=draw(st.lists(angle, min_size=size, max_size=size)))


def motion_dict(request, start) -> dict:
    """The motion of a PlanPath request or ExecutePath goal as the checks take it (empty
    limits: the node's; ``start``: the start diagonals, None for the node's current)."""
    goal = request.goal
    return {'method': request.method, 'resolution': request.resolution,
            'linkage': request.linkage, 'start': None if start is None else list(start),
            **{k: list(getattr(request, k)) or [v] for k, v in NODE_LIMITS.items()},
            'goal': {'type': goal.type, 'diagonals': list(goal.deformation.diagonals),
                     'creases': list(goal.creases), 'fold_angles': list(goal.fold_angles)}}


@st.composite
def motion(draw, n: int, known) -> dict:
    """The goal, method, limits, resolution and linkage of a plan or an execution: all
    sane, one field or all of them adversarial."""
    bad = draw(st.sampled_from((None,) * 4 + ('goal', 'method', 'limits', 'resolution', 'all')))
    sane = {f: bad not in (f, 'all') for f in ('goal', 'method', 'limits', 'resolution')}
    return {'goal': draw(goals(n, known, sane['goal'])),
            'method': draw(methods(('auto', 'linear', 'manhattan'), sane['method'])),
            'max_velocity': draw(limits(n, sane['limits'])),
            'max_acceleration': draw(limits(n, sane['limits'])),
            'resolution': draw(resolutions(sane['resolution'])),
            'linkage': draw(st.sampled_from((True, True, False)))}


# --- command lines: the same requests for the CLI ----------------------------------------


def signs_text(signs: Sequence[int]) -> str:
    return ','.join({1: '+', -1: '-', 0: '0'}.get(s, str(s)) for s in signs)


def angles_arg(flag: str, values: Sequence[float], degrees: bool) -> str:
    """``--FLAG=...`` in rad, or ``--FLAG-deg=...`` in degrees."""
    text = ','.join(repr(math.degrees(v) if degrees else float(v)) for v in values)
    return f'--{flag}{"-deg" if degrees else ""}={text}'


def cli_args(kind: str, fold: Fold, request, degrees: bool = False) -> List[str]:
    """The command line of a DescribeFold ('stretch'), SampleDeformations ('sample'),
    ForwardKinematics ('fk') or PlanPath ('plan', with a start) request, angles in rad or
    degrees: the node's fold, seed -1 (fresh) and empty limits are the CLI's defaults."""
    flat = list(fold.triangles)
    tree = ';'.join(','.join(map(str, flat[k:k + 3])) for k in range(0, len(flat), 3)) \
        or fold.tree
    args = [] if fold.own else [angles_arg('sector-angles', fold.sector_angles, degrees)] + [
        f'--tree={tree}'] * bool(tree)
    argv = [kind, *args, '--json']
    if kind == 'sample':
        return argv + [f'--count={request.count}'] + [f'--seed={request.seed}'] * (
            request.seed != -1) + [f'--method={request.method}'] * bool(request.method) + [
            f'--signs={signs_text(request.signs)}'] * bool(request.signs)
    if kind == 'fk':
        return argv + [angles_arg('diagonals', request.diagonals, degrees),
                       f'--signs={signs_text(request.signs)}']
    if kind == 'stretch':
        return argv
    goal = request.goal
    argv += [angles_arg('start-diagonals', request.start.diagonals, degrees),
             f'--start-signs={signs_text(request.start.signs)}']
    if goal.type == 'fold_angles':
        argv.append(f'--goal-fold-angles{"-deg" if degrees else ""}=' + ','.join(
            f'{c}:{math.degrees(a) if degrees else a!r}'
            for c, a in zip(goal.creases, goal.fold_angles)))
    elif goal.type == 'deformation':
        argv += [angles_arg('goal-diagonals', goal.deformation.diagonals, degrees),
                 f'--goal-signs={signs_text(goal.deformation.signs)}']
    else:
        argv.append(f'--goal={goal.type}')
    for name, default in NODE_LIMITS.items():
        values = ','.join(map(repr, list(getattr(request, name)) or [default]))
        argv.append(f'--{name.replace("_", "-")}={values}')
    return argv + [f'--method={request.method}'] * bool(request.method) + [
        f'--resolution={request.resolution!r}'] * bool(request.resolution) + [
        '--linkage'] * request.linkage


@st.composite
def fold_files(draw, texts: Sequence[str]) -> str:
    """A FOLD file's text: one of ``texts`` (valid files), with a key set to a strange
    value or dropped, cut short, or not JSON at all."""
    text = draw(st.sampled_from(texts))
    kind = draw(st.sampled_from(('as is', 'as is', 'value', 'drop', 'cut', 'garbage')))
    if kind in ('value', 'drop'):
        data = json.loads(text)
        key = draw(st.sampled_from(sorted(data)))
        value = draw(st.sampled_from((None, [], {}, 'x', -1, 1e300, [[0.0]], [None])))
        return json.dumps({k: value if k == key else v for k, v in data.items()
                           if k != key or kind == 'value'})
    if kind == 'cut':
        return text[:draw(st.integers(0, len(text) - 1))]
    return draw(st.sampled_from(('', 'null', '[]', '{}', '\x00', 'NaN'))) if kind == 'garbage' \
        else text


@st.composite
def cli_patterns(draw, path: str, out: str) -> List[str]:
    """``pattern info|plan`` of the FOLD file at ``path``, or a mistyped command line."""
    if draw(st.booleans()):
        words = st.sampled_from(('sample', 'fk', 'stretch', 'plan', 'pattern', 'info', '--json',
                                 '--count', '--seed', '-1', 'nan', '--tree', 'fan:9', '--signs',
                                 '+,+', '--goal', 'flat', '--help', '--sector-angles', '1,1,1',
                                 '--resolution', '--linkage', '--method', 'uniform', '', '--'))
        return draw(st.lists(words | st.text(max_size=8), max_size=6))
    tree = draw(st.sampled_from(([], [], ['--tree=fan:1'], ['--tree=x'])))
    if draw(st.booleans()):
        return ['pattern', 'info', path, '--json', *tree]
    goal = draw(st.sampled_from(('--goal=target', '--goal=flat', '--goal-fold-angles-deg=1:30',
                                 '--goal-fold-angles-deg=0:-200', '--goal=x')))
    return ['pattern', 'plan', path, '--json', goal, f'--out={out}', *tree]
