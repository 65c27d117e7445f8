"""Crease patterns with many interior vertices: topology, couplings, forward kinematics and
configurations solved inside every vertex's DStretch.

Checked independently of the solver: every face rigid (all pairwise distances of its
vertices kept, with each vertex placed once), fold angles measured as dihedral angles of the
placed faces, the assignment, and Miura-ori's closed form (all zigzag creases fold alike,
``tan(|rho_straight| / 2) = cos(gamma) tan(|rho_zigzag| / 2)``).
"""

import itertools

import numpy as np
import pytest

from pattern_checks import check_rigid, check_state, placed
import pattern_makers
from pattern_makers import fold_document, miura, squares_in_a_row
from fold_planner.patterns import pattern_kinematics as pk
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern, ear_tree
from fold_planner.patterns.fold_format import FoldFileError, read_fold
from fold_planner.patterns.pattern_solve import solve_pattern
from fold_planner.simplex.construction_tree import make_tree


@pytest.mark.parametrize('rows, cols, letters', [(3, 3, 'MV'), (4, 5, 'VM'), (5, 4, 'MV')])
def test_miura_meets_its_closed_form(rows, cols, letters):
    gamma = np.radians(55.0)
    pattern = crease_pattern(read_fold(miura(rows, cols, gamma, letters=tuple(letters))))
    assert len(pattern.vertices) == (rows - 1) * (cols - 1)
    assert pattern.exact_couplings + pattern.numerical_couplings == len(pattern.shared)
    edge = int(pattern.vertices[0].edges[0])
    angle = 0.9 if pattern.doc.edges_assignment[edge] == 'V' else -0.9
    state = solve_pattern(CoupledPattern(pattern), {edge: angle}, rng=1)
    rho = check_state(pattern, state, {edge: angle})
    ends = pattern.doc.edges_vertices[pattern.creases] // (cols + 1)
    zigzag = ends[:, 0] != ends[:, 1]
    assert np.ptp(np.abs(rho[zigzag])) < 1e-9
    straight = np.tan(np.abs(rho[~zigzag]) / 2)
    assert np.abs(straight - np.cos(gamma) * np.tan(np.abs(rho[zigzag][0]) / 2)).max() < 1e-9


def test_a_row_of_vertices_is_all_exact():
    pattern = crease_pattern(read_fold(miura(2, 6)))
    assert len(pattern.vertices) == 5 and len(pattern.shared) == 4
    assert pattern.exact_couplings == 4 and pattern.numerical_couplings == 0
    for vertex in pattern.vertices:             # shared creases are ears of the tree
        ears = {int(i) for i, e in enumerate(vertex.edges) if e in pattern.shared}
        tris = {tuple(t) for t in vertex.fold.tree.triangles.tolist()}
        n = vertex.fold.n
        assert all(tuple(sorted(((i - 1) % n, i, (i + 1) % n))) in tris for i in ears)


def test_grid_couplings_are_split():
    pattern = crease_pattern(read_fold(miura(4, 4)))
    assert len(pattern.vertices) == 9 and len(pattern.shared) == 12
    assert 0 < pattern.exact_couplings < 12


@pytest.mark.parametrize('n, ears', [(4, [0, 2]), (6, [1, 3, 5]), (7, [0, 3]), (5, [])])
def test_ear_tree_has_its_ears(n, ears):
    tris = ear_tree(n, ears) if ears else [(0, k, k + 1) for k in range(1, n - 1)]
    tree = make_tree(tris, n)
    have = {tuple(t) for t in tree.triangles.tolist()}
    assert all(tuple(sorted(((i - 1) % n, i, (i + 1) % n))) in have for i in ears)


def test_hinges_between_boundary_vertices_fold_freely():
    """A square cut by one crease corner to corner: no interior vertex, one free hinge."""
    doc = read_fold(fold_document(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]),
                                  [[0, 1, 2], [0, 2, 3]], lambda u, v: 'V'))
    pattern = crease_pattern(doc)
    assert not pattern.vertices and len(pattern.creases) == 1
    system = CoupledPattern(pattern)
    state = system.state(np.zeros(0), [], {int(pattern.creases[0]): 1.1})
    coords, closure = placed(pattern, state)
    check_rigid(pattern, coords)
    assert pk.measured_fold_angles(pattern, coords) == pytest.approx([1.1], abs=1e-12)


def _square_with_hole():
    outer = [[0, 0], [3, 0], [3, 3], [0, 3]]
    inner = [[1, 1], [2, 1], [2, 2], [1, 2]]
    faces = [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
    return fold_document(np.array(outer + inner), faces, lambda u, v: 'U')


def test_holes_and_pieces_are_refused():
    with pytest.raises(FoldFileError, match='faces_vertices: the sheet is not a disk.*hole'):
        crease_pattern(read_fold(_square_with_hole()))
    two = fold_document(np.array([[0, 0], [1, 0], [0, 1], [3, 0], [4, 0], [3, 1]]),
                        [[0, 1, 2], [3, 4, 5]], lambda u, v: 'U')
    with pytest.raises(FoldFileError, match='2 separate pieces'):
        crease_pattern(read_fold(two))


def test_a_pinch_is_refused_and_hinges_are_not_solved():
    bowtie = fold_document(np.array([[0, 0], [1, 0], [1, 1], [2, 1], [2, 2]]),
                           [[0, 1, 2], [2, 3, 4]], lambda u, v: 'U')
    with pytest.raises(FoldFileError, match='vertex 2 form separate fans'):
        crease_pattern(read_fold(bowtie))
    from fold_planner.errors import FoldInputError
    doc = read_fold(fold_document(np.array([[0, 0], [1, 0], [1, 1], [0, 1]]),
                                  [[0, 1, 2], [0, 2, 3]], lambda u, v: 'V'))
    system = CoupledPattern(crease_pattern(doc))
    with pytest.raises(FoldInputError, match='driven: edge .* is no crease at an interior'):
        solve_pattern(system, {int(system.hinges()[0]): 0.2})


def test_a_vertex_with_two_creases_is_refused_clearly():
    """A straight crease through an interior vertex (two collinear creases, F elsewhere)."""
    coords = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [1, 0], [1, 2]])
    faces = [[0, 5, 4], [5, 1, 4], [1, 2, 4], [2, 6, 4], [6, 3, 4], [3, 0, 4]]
    doc = fold_document(coords, faces, lambda u, v: 'V' if {u, v} in ({4, 5}, {4, 6})
                        else 'F')
    with pytest.raises(FoldFileError, match='vertex 4: 2 creases'):
        crease_pattern(read_fold(doc))


def test_degrees_of_freedom_next_to_flat():
    """Miura-ori and a row of vertices move with one degree of freedom; a quad mesh with its
    inner vertices moved at random (still flat, so developable) is locked at flat: no
    configuration is found next to flat, and no choice of branch at its four vertices
    leaves a first-order fold (0 degrees of freedom, proved)."""
    from fold_planner.patterns.flat_lock import flat_lock
    from fold_planner.patterns.pattern_solve import dof_at_flat
    for doc in (miura(3, 3), miura(4, 4), miura(2, 5)):
        assert dof_at_flat(CoupledPattern(crease_pattern(read_fold(doc)))) == 1
    rng = np.random.default_rng(8)
    perturbed = miura(3, 3, letters=('U', 'U'))
    for v in (5, 6, 9, 10):                                  # the interior vertices
        perturbed['vertices_coords'][v] = list(np.add(perturbed['vertices_coords'][v],
                                                      rng.uniform(-0.08, 0.08, 2)))
    locked = crease_pattern(read_fold(perturbed))
    assert len(locked.vertices) == 4
    assert dof_at_flat(CoupledPattern(locked)) == 0
    assert 'branches' in flat_lock(locked).locked and not flat_lock(locked, whole=False).locked
    free = crease_pattern(read_fold(miura(3, 3, letters=('U', 'U'))))
    assert dof_at_flat(CoupledPattern(free)) == 1
    hinge = crease_pattern(read_fold(fold_document(
        np.array([[0, 0], [1, 0], [1, 1], [0, 1]]), [[0, 1, 2], [0, 2, 3]], lambda u, v: 'V')))
    assert dof_at_flat(CoupledPattern(hinge)) == 1


def test_miura_folds_from_flat_along_its_closed_form():
    from fold_planner.patterns.pattern_path import fold_from_flat
    gamma = np.radians(60.0)
    pattern = crease_pattern(read_fold(miura(4, 4, gamma)))
    edge = int(pattern.vertices[0].edges[1])
    angle = 2.0 if pattern.doc.edges_assignment[edge] == 'V' else -2.0
    path = fold_from_flat(CoupledPattern(pattern), {edge: angle}, step=0.05)
    assert len(path) == 41 and not path[0].fold_angles.any()
    rho = np.array([state.fold_angles[pattern.creases] for state in path])
    assert np.all(np.diff(np.abs(rho), axis=0) >= -1e-12)          # folds monotonically
    ends = pattern.doc.edges_vertices[pattern.creases] // 5
    zigzag = ends[:, 0] != ends[:, 1]
    for state in path[1::8] + path[-1:]:
        r = check_state(pattern, state, {})
        straight = np.tan(np.abs(r[~zigzag]) / 2)
        assert np.abs(straight - np.cos(gamma) * np.tan(np.abs(r[zigzag][0]) / 2)).max() < 1e-9
    assert path[-1].fold_angles[edge] == pytest.approx(angle, abs=1e-9)


def test_a_locked_pattern_has_no_path():
    from fold_planner.errors import GoalUnreachableError
    from fold_planner.patterns.pattern_path import fold_from_flat
    rng = np.random.default_rng(8)
    doc = miura(3, 3, letters=('U', 'U'))
    for v in (5, 6, 9, 10):
        doc['vertices_coords'][v] = list(np.add(doc['vertices_coords'][v],
                                                rng.uniform(-0.08, 0.08, 2)))
    pattern = crease_pattern(read_fold(doc))
    with pytest.raises(GoalUnreachableError, match='goal: no configuration'):
        fold_from_flat(CoupledPattern(pattern), {int(pattern.vertices[0].edges[0]): 0.5})


def test_faces_may_not_penetrate_along_a_path():
    """Three squares hinged in a row: folding both hinges alike, the outer squares meet at
    120 deg (an equilateral prism) and cross beyond it."""
    from fold_planner.errors import NoPathError
    from fold_planner.patterns.face_collision import penetrations
    from fold_planner.patterns.pattern_path import fold_from_flat
    doc = squares_in_a_row()
    pattern = crease_pattern(read_fold(doc))
    system = CoupledPattern(pattern)
    hinges = pattern.creases.tolist()
    for degrees, hit in ((100, []), (119.9, []), (120.1, [[0, 2]]), (170, [[0, 2]])):
        state = system.state(np.zeros(0), [], dict.fromkeys(hinges, np.radians(degrees)))
        assert penetrations(pattern, placed(pattern, state)[0]).tolist() == hit
    path = fold_from_flat(system, dict.fromkeys(hinges, np.radians(110)))
    assert len(path) == 40 and path[-1].fold_angles[hinges] == pytest.approx([1.9199] * 2,
                                                                             abs=1e-4)
    with pytest.raises(NoPathError, match='faces 0 and 2 penetrate'):
        fold_from_flat(system, dict.fromkeys(hinges, np.radians(150)))
    assert len(fold_from_flat(system, dict.fromkeys(hinges, np.radians(150)),
                              physical=False)) == 54


def test_a_goal_past_a_penetration_gives_the_furthest_configuration_reached():
    """The three squares to 150 deg: the plan stops where the outer squares meet (120 deg,
    the equilateral prism) and says how far that is from the goal; its valid part is
    kept, timed within the resolution and free of penetration."""
    from fold_planner.errors import StoppedPathError
    from fold_planner.patterns.face_collision import penetrations
    from fold_planner.patterns.pattern_motion import plan_motion
    doc = squares_in_a_row()
    pattern = crease_pattern(read_fold(doc))
    hinges = pattern.creases.tolist()
    with pytest.raises(StoppedPathError, match='faces 0 and 2 penetrate.* the furthest '
                       'configuration reached .* misses the goal by 3[0-4].* deg') as err:
        plan_motion(pattern, dict.fromkeys(hinges, np.radians(150)))
    last = np.degrees(err.value.path[-1].fold_angles[hinges])
    assert np.all((last <= 120) & (last > 120 - np.degrees(0.08)))
    motion = err.value.motion
    assert motion.states[-1] is err.value.path[-1] and motion.positions[0] == pytest.approx(0)
    assert np.abs(np.diff(motion.positions, axis=0)).max() <= 0.02 * (1 + 1e-9)
    assert motion.target_error == pytest.approx(np.radians(150) - np.radians(last).min())
    for state in motion.states:
        check_state(pattern, state, {})
        assert penetrations(pattern, placed(pattern, state)[0]).size == 0


def _sectors(pattern, vertex) -> np.ndarray:
    """Sector angles (rad) around an interior vertex, measured from the flat coordinates."""
    flat = pattern.doc.flat_coords
    ends = pattern.doc.edges_vertices[vertex.edges]
    other = np.where(ends[:, 0] == vertex.vertex, ends[:, 1], ends[:, 0])
    d = flat[other] - flat[vertex.vertex]
    turn = np.sort(np.arctan2(d[:, 1], d[:, 0]))
    return np.diff(np.append(turn, turn[0] + 2 * np.pi))


def test_the_waterbomb_tessellation_is_made_of_flat_foldable_degree_6_vertices():
    """Every interior vertex: six creases, Kawasaki (alternate sectors sum to pi) and
    Maekawa (|M - V| = 2); a base centre has sectors 45, 90, 45, 45, 90, 45 deg."""
    from pattern_makers import waterbomb
    pattern = crease_pattern(read_fold(waterbomb(10, 10)))
    assert (len(pattern.vertices), len(pattern.creases)) == (266, 865)
    centres = 0
    for vertex in pattern.vertices:
        sectors = _sectors(pattern, vertex)
        assert len(sectors) == 6 and abs(sectors[::2].sum() - np.pi) < 1e-12
        letters = pattern.doc.edges_assignment[vertex.edges].tolist()
        assert abs(letters.count('M') - letters.count('V')) == 2
        turned = [np.roll(np.degrees(sectors), k) for k in range(6)]
        centres += any(np.allclose(t, [45, 90, 45, 45, 90, 45]) for t in turned)
    assert centres == 95                         # 10 or 9 bases per strip inside the sheet


def test_the_waterbomb_tessellation_is_solved_from_a_bounded_fold_angle_start():
    """Its vertex-by-vertex start misses (every vertex is super-singular at flat); the
    fold-angle start (every entry of each loop product, the assignment as bounds) finds a
    configuration, exact at every vertex, that keeps the assignment."""
    from pattern_makers import waterbomb
    from fold_planner.patterns.pattern_charts import charted_start
    pattern = crease_pattern(read_fold(waterbomb(3, 3)))
    system = CoupledPattern(pattern)
    edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
    charts, x, signs = charted_start(system, {edge: 1.0}, np.random.default_rng(0))
    assert np.min(charts.b - charts.a @ x) >= 0.0
    state = solve_pattern(system, {edge: 1.0}, rng=0)
    check_state(pattern, state, {edge: 1.0})


def test_a_hinge_the_goal_does_not_name_stays_where_it_is():
    """Three squares: hinge 3 to 8 deg, then hinge 5 to 60 deg straight on; hinge 3 keeps
    its 8 deg at every point.  A goal where the sheet already is gives no motion."""
    from fold_planner.patterns.pattern_motion import plan_motion
    doc = squares_in_a_row()
    pattern = crease_pattern(read_fold(doc))
    assert pattern.creases.tolist() == [3, 5]
    first = plan_motion(pattern, {3: np.radians(8)})
    motion = plan_motion(pattern, {5: np.radians(60)}, back=first.path_from_flat)
    assert motion.origin and motion.target_error < 1e-12
    assert np.allclose(motion.positions[:, 0], np.radians(8), atol=1e-15)
    for state in motion.states:
        check_state(pattern, state, {3: np.radians(8)})
    still = plan_motion(pattern, {5: np.radians(60)}, back=motion.path_from_flat)
    assert len(still.states) == 1 and still.duration == 0.0 and still.target_error < 1e-12


def test_a_flat_facet_crease_splits_a_panel_that_stays_flat(tmp_path):
    """A Miura-ori 3x3 with one panel cut by an F diagonal folds as the uncut one (the F
    crease is no joint), both halves of the panel coplanar at every point of a plan; the
    picture draws F apart from M and V."""
    from fold_planner.patterns.pattern_motion import motion_animation, plan_motion
    from fold_planner.patterns.picture import draw
    doc = miura(3, 3)
    a, b, c, d = doc['faces_vertices'][4]
    doc['faces_vertices'][4:5] = [[a, b, c], [a, c, d]]
    doc['edges_vertices'].append([a, c])
    doc['edges_assignment'].append('F')
    cut, whole = crease_pattern(read_fold(doc)), crease_pattern(read_fold(miura(3, 3)))
    assert cut.creases.tolist() == whole.creases.tolist()
    edge = int(next(e for e in whole.creases if whole.doc.edges_assignment[e] == 'V'))
    ours = solve_pattern(CoupledPattern(cut), {edge: 0.9}, rng=0).fold_angles
    plain = solve_pattern(CoupledPattern(whole), {edge: 0.9}, rng=0).fold_angles
    assert np.abs(ours[:len(plain)] - plain).max() < 1e-9
    motion = plan_motion(cut, {edge: 2.0})
    assert motion.target_error < 1e-9
    for state in motion.states:
        check_state(cut, state, {})
        xyz = placed(cut, state)[0]
        normals = [np.cross(xyz[q] - xyz[p], xyz[r] - xyz[p]) for p, q, r in ((a, b, c),
                                                                              (a, c, d))]
        cosine = normals[0] @ normals[1] / np.linalg.norm(normals[0]) / np.linalg.norm(
            normals[1])
        assert cosine > 1 - 1e-12
    picture = tmp_path / 'cut.png'
    draw(motion_animation(cut, motion), str(picture))
    from PIL import Image
    with Image.open(picture) as image:
        pixels = np.asarray(image.convert('RGB'), dtype=int)
    green = (pixels[..., 1] > 120) & (pixels[..., 0] < 90) & (pixels[..., 2] < 90)
    assert green.sum() > 20


def _crossings(coords: np.ndarray, faces) -> set:
    """Independently of the package: faces (pairs) one of whose triangles (fans) has an edge
    crossing the inside of a triangle of the other, for faces that share no edge."""
    tris = [(f, face[0], face[k], face[k + 1]) for f, face in enumerate(faces)
            for k in range(1, len(face) - 1)]
    found = set()
    for (f, *a), (g, *b) in itertools.product(tris, tris):
        if f == g or len(set(faces[f]) & set(faces[g])) >= 2:
            continue
        p, q = coords[a], coords[b]
        normal = np.cross(q[1] - q[0], q[2] - q[0])
        for u, v in ((0, 1), (1, 2), (2, 0)):
            du, dv = (p[u] - q[0]) @ normal, (p[v] - q[0]) @ normal
            if du * dv >= 0:
                continue
            x = p[u] + du / (du - dv) * (p[v] - p[u])           # where it crosses the plane
            w = [np.cross(q[(k + 1) % 3] - q[k], x - q[k]) @ normal for k in range(3)]
            if min(w) > 1e-9 * (normal @ normal):
                found.add((min(f, g), max(f, g)))
    return found


@pytest.mark.parametrize('make', [lambda: miura(3, 3), lambda: pattern_makers.waterbomb(2, 2),
                                  lambda: pattern_makers.huffman_grid(2)])
def test_face_penetrations_are_every_pair_of_faces_that_cross(make):
    """Panels placed by the panel tree from random crease angles (not closed: faces pass
    through each other): the faces the broad and narrow phases find penetrating are exactly
    the pairs an edge of one crosses the inside of the other.  The compiled kernel of large
    patterns, run on each state and on the batch, finds one of those pairs, in the first
    state that has any."""
    from fold_planner.patterns.face_collision import _first_compiled, penetrations
    pattern = crease_pattern(read_fold(make()))
    rng = np.random.default_rng(5)
    tree = pk.panel_tree(pattern)
    seen, batch, first = 0, [], None
    for k in range(15):
        rho = np.zeros(len(pattern.doc.edges_vertices))
        rho[pattern.creases] = rng.uniform(-3.0, 3.0, len(pattern.creases)) * (k % 4 > 0)
        coords = pk.vertex_coords(pattern, *pk.panel_poses(pattern, rho, tree))
        expected = _crossings(coords, pattern.doc.faces_vertices)
        assert set(map(tuple, penetrations(pattern, coords).tolist())) == expected
        hit = _first_compiled(pattern, coords[None])
        assert (hit is None) if not expected else (hit[0] == 0 and hit[1] in expected)
        seen += len(expected)
        batch.append(coords)
        first = k if first is None and expected else first
    assert seen >= 5 and first > 0                         # the test has teeth
    assert _first_compiled(pattern, np.array(batch))[0] == first


def test_two_groups_of_vertices_fold_apart_and_an_undriven_group_stays_flat():
    """Two degree-4 vertices that share no crease (faces between them: a diamond): two
    groups, each one degree of freedom.  A goal on one group leaves the other exactly flat
    (vertex 8 has a straight line of creases through it, so its first step is solved from
    a fold-angle start, which folded vertex 9 a little before); goals on both reach both."""
    from fold_planner.patterns.exact_forest import exact_forest
    from fold_planner.patterns.pattern_motion import plan_motion
    from fold_planner.patterns.pattern_solve import dof_at_flat
    coords = np.array([[0, 0], [2, 0], [4, 0], [4, 1], [4, 2], [2, 2], [0, 2], [0, 1], [1, 1],
                       [3, 1.1]])
    faces = [[0, 1, 8], [8, 1, 9, 5], [8, 5, 6, 7], [0, 8, 7], [1, 2, 9], [9, 2, 3],
             [9, 3, 4, 5]]
    pattern = crease_pattern(read_fold(fold_document(coords, faces, lambda u, v: 'U')))
    a, b = pattern.vertices
    assert (a.vertex, b.vertex, len(pattern.shared)) == (8, 9, 0)
    system = CoupledPattern(pattern)
    assert dof_at_flat(system) == 2 and exact_forest(system) is not None
    edge = int(a.edges[0])
    motion = plan_motion(pattern, {edge: 1.2})
    assert motion.target_error < 1e-9
    for state in motion.states:
        check_state(pattern, state, {})
        assert np.all(state.fold_angles[b.edges] == 0.0)
    goal = {edge: 1.2, int(b.edges[0]): -0.9}
    motion = plan_motion(pattern, goal)
    assert motion.target_error < 1e-9
    for state in motion.states:
        check_state(pattern, state, {})
    check_state(pattern, motion.states[-1], goal)
