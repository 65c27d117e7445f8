"""Vertices and patterns proved unable to leave flat with their assignment, against
independent references: the exact configurations of single vertices next to flat in every
stratum, a general-purpose optimiser, and the pattern solver."""

import copy
import itertools
import json

import numpy as np
import pytest
import scipy.optimize

from pattern_makers import bird_tree, huffman_grid, miura, waterbomb
from test_pattern_cli import run, write
from fold_planner.errors import GoalUnreachableError
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.flat_lock import flat_lock, quadric_range, vertex_stuck
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.pattern_motion import plan_motion
from fold_planner.patterns.pattern_sample import sample_pattern
from fold_planner.patterns.pattern_solve import dof_at_flat, solve_pattern
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold


def _sectors(n: int, rng: np.random.Generator) -> np.ndarray:
    """Random sector angles (rad) of a developable vertex of ``n`` creases."""
    alpha = rng.uniform(0.4, 1.6, n)
    return alpha * 2 * np.pi / alpha.sum()


def _near_flat(alpha: np.ndarray, rng: np.random.Generator, count: int = 200) -> np.ndarray:
    """Fold angles (count * 2^(n-2), n) of exact configurations of the vertex a thousandth
    of the way from flat to random points of its DStretch, in every stratum."""
    fold = SingleVertexFold(alpha)
    flat = fold.flat().diagonals
    beta = flat + 1e-3 * (fold.sample(count, rng=rng).diagonals - flat)
    signs = np.array(list(itertools.product([-1, 1], repeat=fold.n - 2)), dtype=np.int8)
    return Deformations(fold, np.repeat(beta, len(signs), axis=0),
                        np.tile(signs, (count, 1))).fold_angles


@pytest.mark.parametrize('n', [4, 5, 6])
def test_a_vertex_is_stuck_only_where_no_configuration_next_to_flat_keeps_it(n):
    """For every M/V assignment of random vertices: a stuck verdict never meets an exact
    configuration next to flat on the assignment's sides; at degree 4 (one degree of
    freedom, whose two branches the samples all lie on) a free one always does."""
    rng = np.random.default_rng(n)
    verdicts = set()
    for _ in range(6):
        alpha = _sectors(n, rng)
        rho = _near_flat(alpha, rng)
        for sides in itertools.product([-1.0, 1.0], repeat=n):
            kept = bool(np.any(np.all(np.array(sides) * rho >= -1e-12, axis=1)))
            stuck = bool(vertex_stuck(alpha, ''.join('V' if c > 0 else 'M' for c in sides)))
            assert not (stuck and kept), (alpha, sides)
            if n == 4:
                assert stuck != kept, (alpha, sides)
            verdicts.add(stuck)
    assert verdicts == {True, False}


def test_the_quadric_range_is_what_an_optimiser_finds():
    """The least and largest sum_{i<j} u_i u_j sin(phi_j - phi_i) over sum_i u_i c_i = 0,
    u on the sides, sum |u| = 1: SLSQP from many starts never goes past them, and comes
    within 1e-6 of both on polytopes of few dimensions (5 and 6 creases)."""
    rng = np.random.default_rng(3)
    for n in (5, 6, 8):
        alpha, sides = _sectors(n, rng), rng.choice([-1.0, 1.0], n)
        phi = np.concatenate([[0.0], np.cumsum(alpha[:-1])])
        span = quadric_range(phi, sides)
        if span is None:
            continue
        quad = lambda u: sum(u[i] * u[j] * np.sin(phi[j] - phi[i])      # noqa: E731
                             for i in range(n) for j in range(i + 1, n))
        cons = [{'type': 'eq', 'fun': lambda u: [u @ np.cos(phi), u @ np.sin(phi),
                                                 sides @ u - 1.0]}]
        bounds = [(0, None) if s > 0 else (None, 0) for s in sides]
        found = [scipy.optimize.minimize(lambda u, k=k: k * quad(u), sides * rng.random(n),
                                         method='SLSQP', bounds=bounds, constraints=cons,
                                         options={'ftol': 1e-14, 'maxiter': 500})
                 for k in (1.0, -1.0) for _ in range(15)]
        low = min(r.fun for r in found[:15] if r.success)
        high = max(-r.fun for r in found[15:] if r.success)
        close = 1e-6 if n < 8 else np.inf
        assert span[0] - 1e-9 <= low <= span[0] + close
        assert span[1] - close <= high <= span[1] + 1e-9


def _flipped(doc: dict, edge: int) -> dict:
    """``doc`` with the assignment of ``edge`` turned (M <-> V)."""
    out = copy.deepcopy(doc)
    out['edges_assignment'][edge] = 'M' if out['edges_assignment'][edge] == 'V' else 'V'
    return out


def test_a_miura_ori_with_a_turned_crease_is_locked_and_the_solver_agrees():
    """Turning one crease of a 3x3 Miura-ori breaks Maekawa's count at its vertex (which
    then holds its neighbours flat) or makes the branches of the four vertices disagree:
    locked at flat, and the solver finds no configuration a milliradian from flat either.
    The Miura-ori itself, all mountains (it folds along its straight lines), a waterbomb
    and a Huffman tessellation and bird-base trees folded from flat are never locked."""
    doc = miura(3, 3)
    creases = crease_pattern(read_fold(doc)).creases
    locked = 0
    for e in creases.tolist():
        pattern = crease_pattern(read_fold(_flipped(doc, e)))
        lock = flat_lock(pattern)
        if lock.locked:
            locked += 1
            side = -1.0 if pattern.doc.edges_assignment[e] == 'M' else 1.0
            with pytest.raises(GoalUnreachableError):
                solve_pattern(CoupledPattern(pattern), {e: side * 1e-3}, 0, tries=2)
            assert dof_at_flat(CoupledPattern(pattern)) == 0
    assert locked >= 8
    free = [miura(3, 3), miura(3, 3, letters=('M', 'M')), waterbomb(3, 3), huffman_grid(4)]
    for seed in range(3):                         # M/V from a configuration sampled from flat
        tree = bird_tree(rng=seed)
        rho = sample_pattern(crease_pattern(read_fold(tree)), 1, rng=seed)[0].fold_angles
        tree['edges_assignment'] = [('V' if rho[e] > 0 else 'M') if letter == 'U' else letter
                                    for e, letter in enumerate(tree['edges_assignment'])]
        free.append(tree)
    for doc in free:
        lock = flat_lock(crease_pattern(read_fold(doc)))
        assert not lock.locked and not lock.stuck


def test_every_two_turned_creases_of_a_miura_ori_get_a_verdict_the_solver_agrees_with():
    """All 66 pairs of turned creases of a 3x3 Miura-ori (some leave a vertex with a crease
    held flat, whose linear solutions are a line): a verdict for each; where it is locked,
    the solver finds no configuration a milliradian from flat on any of 3 creases."""
    doc = miura(3, 3)
    creases = crease_pattern(read_fold(doc)).creases.tolist()
    checked = 0
    for a, b in itertools.combinations(creases, 2):
        pattern = crease_pattern(read_fold(_flipped(_flipped(doc, a), b)))
        if flat_lock(pattern).locked and checked < 4:
            checked += 1
            for e in creases[::4]:
                side = -1.0 if pattern.doc.edges_assignment[e] == 'M' else 1.0
                with pytest.raises(GoalUnreachableError):
                    solve_pattern(CoupledPattern(pattern), {e: side * 1e-3}, 0, tries=2)
    assert checked == 4


def test_a_goal_on_a_locked_pattern_is_refused_saying_why(tmp_path):
    """plan_motion refuses a goal folding a held crease before planning (GoalUnreachableError
    naming the vertex and the broken condition), and one on a pattern locked by its branches
    when no first step is found, with that proof; ``pattern info --json`` reports the lock, 0
    degrees of freedom and the stuck vertices; ``pattern plan`` exits 2 with one line."""
    doc = _flipped(miura(3, 3), 3)
    pattern = crease_pattern(read_fold(doc))
    with pytest.raises(GoalUnreachableError, match='edge 3 must fold, but interior vertex'):
        plan_motion(pattern, {3: -0.3})
    path = write(tmp_path, doc)
    info = json.loads(run('pattern', 'info', path, '--json').stdout)
    assert info['dof_at_flat'] == 0 and info['locked_at_flat']
    assert sorted(info['stuck_at_flat']) == sorted(v.vertex for v in pattern.vertices)
    out = run('pattern', 'plan', path, '--goal-fold-angles-deg', '3:-20', '--out',
              str(tmp_path / 'o.fold'))
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and 'close it to first order' in lines[0]
    turned = _flipped(miura(3, 3), 7)                                   # branches disagree
    with pytest.raises(GoalUnreachableError, match='locked at flat: no fold angles'):
        plan_motion(crease_pattern(read_fold(turned)), {9: 0.2})
    noisy = np.array(turned['vertices_coords']) + np.random.default_rng(4).normal(
        scale=1e-7, size=(16, 2))                 # locked by far more than the noise
    assert flat_lock(crease_pattern(read_fold(dict(turned, vertices_coords=noisy.tolist())))
                     ).locked


def test_a_generic_quad_mesh_is_locked_by_its_branches():
    """A 4x4 quad mesh of U creases (a Miura-ori whose nine interior vertices were moved at
    random in the plane): every choice of one branch per vertex leaves no first-order fold,
    and the solver finds no configuration a milliradian from flat either; the Miura-ori
    itself moves (one degree of freedom).  With the margin of the rank test, 2 of 6 such
    random meshes are proved (this one) and the others get no claim."""
    rng = np.random.default_rng(9)
    doc = miura(4, 4, letters=('U', 'U'))
    inner = [v.vertex for v in crease_pattern(read_fold(doc)).vertices]
    moved = np.array(doc['vertices_coords'])
    moved[inner] += rng.uniform(-0.08, 0.08, (len(inner), 2))
    pattern = crease_pattern(read_fold(dict(doc, vertices_coords=moved.tolist())))
    assert 'branches' in flat_lock(pattern).locked
    with pytest.raises(GoalUnreachableError):
        solve_pattern(CoupledPattern(pattern), {int(pattern.vertices[0].edges[0]): 1e-3}, 0,
                      tries=2)
    exact = crease_pattern(read_fold(doc))
    assert not flat_lock(exact).locked and dof_at_flat(CoupledPattern(exact)) == 1


def test_an_lp_that_stops_short_proves_nothing(monkeypatch):
    """HiGHS stopping on numerical difficulties (status 4) is no claim, not an empty cone:
    a 3x3 Miura-ori, which folds, is then neither locked nor has a vertex stuck."""
    from fold_planner.patterns import flat_branches, flat_lock as lock_module

    class Stopped:
        status, fun = 4, None
    monkeypatch.setattr(flat_branches.scipy.optimize, 'linprog', lambda *a, **k: Stopped())
    lock_module._why_stuck.cache_clear()
    flat_branches.branches.cache_clear()
    try:
        lock = flat_lock(crease_pattern(read_fold(miura(3, 3))))
        assert not lock.locked and not lock.stuck
    finally:
        lock_module._why_stuck.cache_clear()
