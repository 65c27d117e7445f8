"""FOLD in and out of one-vertex crease patterns: reading, refusals, the vertex, animation.

Expectations come from the geometry the builders of ``fold_bases`` are given (spoke angles
in the pattern's own ``(u, v)`` coordinates), never from the code under test.
"""

import copy
import dataclasses
import json

import numpy as np
import pytest

import fold_bases as fb
from fold_planner.errors import FoldInputError
from fold_planner.patterns.fold_format import frames_with_class, read_fold
from fold_planner.patterns.vertex_pattern import animation, vertex_pattern, write_fold

BASES = {
    'square': lambda **kw: fb.square_base(**kw),
    'waterbomb': lambda **kw: fb.waterbomb_base(**kw),
    'waterbomb_reverse': lambda **kw: fb.waterbomb_base(reverse=True, **kw),
    '90x4': lambda **kw: fb.vertex_90x4('VMVV', [60, -60, 60, 0], **kw),
    'degree4': lambda **kw: fb.degree4_vertex(35, 62, 'VVVM', [40, 25, 40, -95],
                                              start_deg=10, **kw),
    'degree6': lambda **kw: fb.degree6_vertex(fold_angles_deg=[30, -20, None, 10, -5, 15],
                                              start_deg=-20, **kw),
}
PLANES = [('xy', False), ('y0', False), ('y0_flipped', False), ('y0', True), ('xy', True)]


def spoke_edges(doc: dict) -> list:
    """FOLD edge index of every spoke (the edge joining vertex 0 to vertex j + 1)."""
    index = {frozenset(e): i for i, e in enumerate(doc['edges_vertices'])}
    return [index[frozenset((0, j + 1))] for j in range(len(doc['test:spokes_deg']))]


def expected(doc: dict, clockwise: bool, angles_key: str = 'edges_foldAngle'):
    """Crease edges, sector angles (rad), assignment and targets (deg) the doc was built with."""
    angles, edge_of = doc['test:spokes_deg'], spoke_edges(doc)
    letters = doc['edges_assignment']
    creases = [j for j in range(len(angles)) if letters[edge_of[j]] != 'F']
    creases = creases[::-1] if clockwise else creases
    first = min(range(len(creases)), key=lambda i: edge_of[creases[i]])
    creases = creases[first:] + creases[:first]
    turn = -1 if clockwise else 1
    sectors = [(turn * (angles[b] - angles[a])) % 360
               for a, b in zip(creases, creases[1:] + creases[:1])]
    edges = [edge_of[j] for j in creases]
    folds = doc.get(angles_key, [None] * len(letters))
    targets = [np.nan if folds[e] is None else folds[e] for e in edges]
    return edges, np.radians(sectors), ''.join(letters[e] for e in edges), np.array(targets)


def normal_of(plane: str, clockwise: bool) -> np.ndarray:
    return np.array(fb.NORMALS[plane], float) * (-1 if clockwise else 1)


def check_pattern(doc: dict, plane: str, clockwise: bool, tol: float) -> None:
    """The pattern read from ``doc`` is the one it was built as."""
    pattern = vertex_pattern(read_fold(doc))
    edges, sectors, letters, targets = expected(doc, clockwise)
    assert pattern.crease_edges.tolist() == edges
    assert pattern.n == len(edges) == len(pattern.sector_angles)
    np.testing.assert_allclose(pattern.sector_angles, sectors, atol=tol, rtol=0)
    assert abs(pattern.sector_angles.sum() - 2 * np.pi) < 1e-12
    assert pattern.assignment == letters
    np.testing.assert_allclose(np.degrees(pattern.target_fold_angles), targets, atol=1e-9)
    np.testing.assert_allclose(pattern.normal, normal_of(plane, clockwise), atol=tol)
    coords = np.array([c + [0] * (3 - len(c)) for c in doc['vertices_coords']], float)
    ends = [sum(doc['edges_vertices'][e]) for e in edges]
    rays = coords[ends] - coords[0]
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    turns = np.cross(rays, np.roll(rays, -1, axis=0)) @ pattern.normal
    np.testing.assert_allclose(turns, np.sin(sectors), atol=3 * tol)
    np.testing.assert_allclose(pattern.x_axis, rays[0], atol=3 * tol)
    assert pattern.closure_error < 1e-4
    assert pattern.apex == 0 and np.allclose(pattern.origin, coords[0])


@pytest.mark.parametrize('plane, clockwise', PLANES)
@pytest.mark.parametrize('name', sorted(BASES))
def test_bases_read_as_built(name, plane, clockwise):
    check_pattern(BASES[name](plane=plane, clockwise=clockwise), plane, clockwise, 1e-9)


@pytest.mark.parametrize('name', ['degree4', 'degree6', 'square'])
def test_first_crease_is_the_smallest_edge_index(name):
    for seed in range(4):
        doc = BASES[name](shuffle_edges=True, seed=seed, plane='y0')
        check_pattern(doc, 'y0', False, 1e-9)


@pytest.mark.parametrize('clockwise', [False, True])
@pytest.mark.parametrize('name', sorted(BASES))
def test_noisy_origami_simulator_export(name, clockwise):
    """y = 0 plane, 3e-6 of coordinate noise, faces triangulated by F chords."""
    doc = BASES[name](plane='y0', noise=3e-6, seed=7, triangulate=True, clockwise=clockwise)
    check_pattern(doc, 'y0', clockwise, 1e-5)
    pattern = vertex_pattern(read_fold(doc))
    assert 0 <= pattern.closure_error < 1e-4
    chords = [e for e, a in enumerate(doc['edges_assignment']) if a == 'F']
    assert pattern.flat_edges == chords  # none for the square base: its faces are triangles


def test_flat_crease_merges_two_sectors():
    """Degree 6 with one crease F: a degree-5 fold whose sector spans both panels."""
    doc = fb.degree6_vertex(assignment='VFVVMV', plane='y0')
    pattern = vertex_pattern(read_fold(doc))
    f_edge = spoke_edges(doc)[1]
    assert pattern.n == 5 and pattern.flat_edges == [f_edge]
    assert pattern.assignment == 'VVVMV' and f_edge not in pattern.crease_edges
    np.testing.assert_allclose(np.degrees(pattern.sector_angles), [75, 65, 50, 70, 100],
                               atol=1e-9)


def test_extra_flat_edge_from_the_centre():
    doc = fb.degree6_vertex(extra_flat_deg=[300], fold_angles_deg=[10] * 6, assignment='U' * 6)
    pattern = vertex_pattern(read_fold(doc))
    f_edge = spoke_edges(doc)[doc['test:spokes_deg'].index(300)]
    assert pattern.n == 6 and pattern.flat_edges == [f_edge]
    assert abs(pattern.sector_angles.sum() - 2 * np.pi) < 1e-12
    np.testing.assert_allclose(np.degrees(pattern.sector_angles), fb.PAPER_SECTORS_DEG,
                               atol=1e-9)
    merged_faces = [f for f, face in enumerate(doc['faces_vertices']) if 0 in face
                    and pattern.face_panels[f] == 5]
    assert len(merged_faces) == 2


def test_sector_of_180_after_merging_is_refused():
    doc = fb.vertex_90x4('UFUU')
    with pytest.raises(FoldInputError, match=r'sector between edges 0 and 2 is 180 deg after '
                       r'merging flat facets F edges \[1\]: must be < 180'):
        vertex_pattern(read_fold(doc))


def test_reflex_sector_is_refused():
    doc = fb.vertex_doc([0, 80, 160], 'UUU')
    with pytest.raises(FoldInputError, match=r'sector between edges 2 and 0 is 200 deg: must'):
        vertex_pattern(read_fold(doc))


def lift_apex(doc: dict, height: float):
    """The document read from ``doc`` with its apex lifted off the plane (a cone)."""
    read = read_fold(doc)
    flat = read.flat_coords.copy()
    flat[0] += height * read.normal
    return dataclasses.replace(read, flat_coords=flat)


def test_small_closure_error_is_reported_and_rescaled():
    height = 1e-3
    pattern = vertex_pattern(lift_apex(fb.vertex_90x4(), height))
    deficit = 2 * np.pi - 4 * np.arccos(height ** 2 / (1 + height ** 2))
    assert 1e-6 < deficit < 1e-4
    assert pattern.closure_error == pytest.approx(deficit, rel=1e-6)
    np.testing.assert_allclose(pattern.sector_angles, np.pi / 2, atol=1e-12)


def test_large_closure_error_is_refused():
    with pytest.raises(FoldInputError, match=r'sum to 359\.9.* rad off 2 pi .*not developable'):
        vertex_pattern(lift_apex(fb.vertex_90x4(), 1e-2))


def test_target_angles_of_a_folded_form_frame():
    doc = fb.degree6_vertex(fold_angles_deg=[30, -20, 40, 10, -5, 15], angles_in_frame=True)
    flat = read_fold(doc)
    assert np.isnan(vertex_pattern(flat).target_fold_angles).all()
    assert frames_with_class(flat, 'foldedForm') == [2]
    assert flat.frames[2]['vertices_coords'] == doc['vertices_coords']
    folded = read_fold(doc, frame=2)
    targets = expected(doc['file_frames'][1] | doc, False)[3]
    np.testing.assert_allclose(np.degrees(vertex_pattern(folded).target_fold_angles), targets)


def test_pre_1_1_fold_angle_name():
    doc = fb.vertex_90x4('VMVV', [60, -60, 60, 0])
    doc['edges_foldAngles'] = doc.pop('edges_foldAngle')
    np.testing.assert_allclose(np.degrees(read_fold(doc).edges_fold_angle[:4]), [60, -60, 60, 0])


def base_90x4() -> dict:
    return fb.vertex_90x4('MVVV', [-60, 60, 60, 0])


def _set(path, value):
    """A mutation that sets ``doc[key][index] = value`` (``path = (key, index)``)."""
    def mutate(doc):
        doc[path[0]][path[1]] = value
    return mutate


def _append(**items):
    def mutate(doc):
        for key, value in items.items():
            doc[key].append(value)
    return mutate


DEFECTS = {
    'missing coords': (lambda d: d.pop('vertices_coords'), r'^vertices_coords: missing'),
    'missing edges': (lambda d: d.pop('edges_vertices'), r'^edges_vertices: missing'),
    'missing faces': (lambda d: d.pop('faces_vertices'),
                      r'^faces_vertices: missing \(required: a crease pattern'),
    'coords type': (_set(('vertices_coords', 3), ['a', 0]), r'^vertices_coords\[3\]: '),
    'edge type': (_set(('edges_vertices', 2), [0]), r'^edges_vertices\[2\]: \[0\] is not'),
    'edge vertex': (_set(('edges_vertices', 7), [3, 12]),
                    r'^edges_vertices\[7\]: vertex 12 does not exist \(9 vertices\)'),
    'non-planar': (_set(('vertices_coords', 5), [1, 1, 0.01]),
                   r'^vertices_coords\[5\]: 0.0.* off the plane of frame 0'),
    'duplicate': (_append(vertices_coords=[1, 1 + 1e-12]),
                  r'^vertices_coords\[9\]: duplicate of vertex 5'),
    'unused': (_append(vertices_coords=[3, 3]), r'^vertices_coords\[9\]: vertex 9 is in no edge'),
    'edge twice': (_append(edges_vertices=[5, 1], edges_assignment='B', edges_foldAngle=0),
                   r'^edges_vertices\[12\]: edge \(1, 5\) is listed twice \(also '
                   r'edges_vertices\[4\]\)'),
    'three faces': (_append(faces_vertices=[0, 1, 5]),
                    r'^edges_vertices\[0\]: edge \(0, 1\) is in more than two faces'),
    'face not edge': (_set(('faces_vertices', 0), [0, 1, 2]),
                      r'^faces_vertices\[0\]: \(1, 2\) is not an edge'),
    'face reversed': (lambda d: d['faces_vertices'][1].reverse(), r'not consistently oriented'),
    'edge in no face': (_append(edges_vertices=[5, 7], edges_assignment='U',
                                edges_foldAngle=None), r'^edges_vertices\[12\]: .* in no face'),
    'angle range': (_set(('edges_foldAngle', 1), 200),
                    r'^edges_foldAngle\[1\] = 200: .* in \[-180, 180\]'),
    'mountain positive': (_set(('edges_foldAngle', 0), 30),
                          r"^edges_foldAngle\[0\] = 30 contradicts edges_assignment 'M'"),
    'valley negative': (_set(('edges_foldAngle', 1), -30),
                        r"^edges_foldAngle\[1\] = -30 contradicts edges_assignment 'V'"),
    'border nonzero': (_set(('edges_foldAngle', 4), 10),
                       r"^edges_foldAngle\[4\] = 10 contradicts edges_assignment 'B'"),
    'unknown letter': (_set(('edges_assignment', 2), 'X'),
                       r"^edges_assignment\[2\] = 'X': unknown assignment"),
    'cut': (_set(('edges_assignment', 2), 'C'),
            r"^edges_assignment\[2\] = 'C': a cut .* not supported"),
    'join': (_set(('edges_assignment', 3), 'J'),
             r"^edges_assignment\[3\] = 'J': a join .* not supported"),
    'border inside': (_set(('edges_assignment', 1), 'B'),
                      r"^edges_assignment\[1\] = 'B' but the edge is in 2 face"),
    'short assignment': (lambda d: d['edges_assignment'].pop(),
                         r'^edges_assignment: must be a list of 12 letters'),
    'parent loop': (lambda d: d.update(file_frames=[
        {'frame_inherit': True, 'frame_parent': 2}, {'frame_inherit': True, 'frame_parent': 1}]),
        r'^file_frames\[0\]: frame_parent chain loops'),
}


@pytest.mark.parametrize('name', sorted(DEFECTS))
def test_defect_is_refused_naming_field_and_index(name):
    mutate, message = DEFECTS[name]
    doc = base_90x4()
    mutate(doc)
    with pytest.raises(FoldInputError, match=message):
        read_fold(doc)


def test_flat_edge_with_an_angle_is_refused():
    doc = fb.vertex_90x4(fold_angles_deg=[0] * 4, triangulate=True)
    doc['edges_foldAngle'][12] = 5
    with pytest.raises(FoldInputError, match=r"edges_foldAngle\[12\] = 5 contradicts .*'F'"):
        read_fold(doc)


def test_file_defects(tmp_path):
    (tmp_path / 'bad.fold').write_text('{"vertices_coords": [[0, 0],')
    with pytest.raises(FoldInputError, match=r'bad\.fold: not valid JSON'):
        read_fold(tmp_path / 'bad.fold')
    (tmp_path / 'list.fold').write_text('[1, 2]')
    with pytest.raises(FoldInputError, match=r'list\.fold: the top level must be a JSON object'):
        read_fold(str(tmp_path / 'list.fold'))
    with pytest.raises(FoldInputError, match=r'missing\.fold: cannot read'):
        read_fold(tmp_path / 'missing.fold')
    with pytest.raises(FoldInputError, match=r'^frame: 3 does not exist \(1 frames\)'):
        read_fold(base_90x4(), frame=3)
    doc = base_90x4()
    doc['file_frames'] = [{'frame_inherit': True, 'frame_parent': 0,
                           'edges_vertices': doc['edges_vertices'][::-1]}]
    with pytest.raises(FoldInputError, match=r'^file_frames\[0\]\.edges_vertices: differs'):
        read_fold(doc, frame=1)


def test_interior_vertex_count_is_refused():
    square = {'vertices_coords': [[0, 0], [1, 0], [1, 1], [0, 1]],
              'edges_vertices': [[0, 1], [1, 2], [2, 3], [3, 0]],
              'edges_assignment': ['B'] * 4, 'faces_vertices': [[0, 1, 2, 3]]}
    with pytest.raises(FoldInputError, match=r'^vertices: 0 interior vertices: a single-vertex '
                       r'fold needs exactly one \(plans and the node take one so far'):
        vertex_pattern(read_fold(square))
    doc = base_90x4()
    doc['vertices_coords'].append([0.5, 0])
    doc['edges_vertices'][0] = [0, 9]
    doc['edges_vertices'].append([9, 1])
    doc['edges_assignment'].append('M')
    doc['edges_foldAngle'].append(-60)
    doc['faces_vertices'] = [_split(f) for f in doc['faces_vertices']]
    with pytest.raises(FoldInputError,
                       match=r'^vertices: 2 interior vertices \[0, 9\]: .*exactly one'):
        vertex_pattern(read_fold(doc))


def _split(face: list) -> list:
    """The face with vertex 9 between its consecutive vertices 0 and 1 (either order)."""
    for i in range(len(face)):
        if {face[i], face[i - 1]} == {0, 1}:
            return face[:i] + [9] + face[i:]
    return face


def test_crease_away_from_the_apex_is_refused():
    doc = fb.vertex_90x4(triangulate=True)
    doc['edges_assignment'][12] = 'U'
    with pytest.raises(FoldInputError, match=r'^edges_vertices\[12\]: crease \[1, 2\] \(U\) does '
                       r'not end at the apex, vertex 0'):
        vertex_pattern(read_fold(doc))


@pytest.mark.parametrize('plane, clockwise', PLANES)
def test_animation_round_trip(tmp_path, plane, clockwise):
    doc = fb.vertex_90x4('VUVU', [90, 0, 90, 0], plane=plane, clockwise=clockwise,
                         triangulate=True)
    read = read_fold(doc)
    pattern = vertex_pattern(read)
    thetas = np.linspace(0, np.pi, 8)
    folds = np.stack([thetas, 0 * thetas, thetas, 0 * thetas], axis=1)
    out = animation(pattern, read, fb.half_fold(thetas), folds, frame_stride=3)
    write_fold(tmp_path / 'anim.fold', out)
    assert (out['file_spec'], out['file_creator']) == (1.2, 'fold_planner')
    assert out['file_classes'] == ['singleModel', 'animation']
    assert {k: v for k, v in out.items() if not k.startswith('file_')} == \
        {k: v for k, v in doc.items() if not k.startswith('file_')}
    points = [f['frame_fold_planner:point'] for f in out['file_frames']]
    assert points == [0, 3, 6, 7]
    assert all(f.get('frame_attributes', ['3D']) == ['3D'] for f in out['file_frames'])
    flat = read.flat_coords
    normal, x_axis = normal_of(plane, clockwise), flat[1] - flat[0]
    basis = np.stack([x_axis, np.cross(normal, x_axis), normal], axis=1)
    local = (flat - flat[0]) @ basis
    edges, faces = np.array(doc['edges_vertices']), doc['faces_vertices']
    lengths = np.linalg.norm(flat[edges[:, 0]] - flat[edges[:, 1]], axis=1)
    for frame, point in enumerate(points, start=1):
        again = read_fold(tmp_path / 'anim.fold', frame=frame)
        assert out['file_frames'][frame - 1]['frame_classes'] == ['foldedForm']
        c, s = np.cos(thetas[point]), np.sin(thetas[point])
        below = local[:, 1] < -1e-12
        want = local.copy()
        want[below] = np.stack([local[below, 0], c * local[below, 1], -s * local[below, 1]], 1)
        np.testing.assert_allclose(again.vertices_coords, flat[0] + want @ basis.T, atol=1e-9)
        xyz = again.vertices_coords
        np.testing.assert_allclose(np.linalg.norm(xyz[edges[:, 0]] - xyz[edges[:, 1]], axis=1),
                                   lengths, atol=1e-9)
        base = faces[pattern.base_face]
        np.testing.assert_allclose(xyz[base], flat[base], atol=1e-9)
        measured = fb.dihedral_angles(xyz, edges, faces)
        wrapped = np.angle(np.exp(1j * (again.edges_fold_angle - measured)))
        np.testing.assert_allclose(wrapped, 0, atol=1e-9)
        np.testing.assert_allclose(again.edges_fold_angle[[0, 2]], thetas[point], atol=1e-12)


@pytest.mark.parametrize('name', sorted(BASES))
def test_flat_animation_reproduces_the_pattern(name):
    doc = BASES[name](plane='y0', triangulate=True, shuffle_edges=True, seed=3)
    read = read_fold(doc)
    pattern = vertex_pattern(read)
    turns = np.concatenate([[0], np.cumsum(pattern.sector_angles)[:-1]])
    frames = np.array([[fb.rotation(2, t) for t in turns]])
    out = animation(pattern, read, frames, np.zeros((1, pattern.n)))
    np.testing.assert_allclose(out['file_frames'][0]['vertices_coords'], read.flat_coords,
                               atol=1e-9)
    ends = read.edges_vertices[pattern.crease_edges].sum(axis=1) - pattern.apex
    assert pattern.vertex_panels[ends].tolist() == list(range(pattern.n))
    np.testing.assert_allclose(pattern.vertex_uv[ends, 1], 0, atol=1e-12)
    assert pattern.vertex_panels[pattern.apex] == 0 and not pattern.vertex_uv[0].any()
    assert pattern.face_panels[pattern.base_face] == 0


def test_animation_inputs_are_checked(tmp_path):
    read = read_fold(fb.vertex_90x4())
    pattern = vertex_pattern(read)
    frames, folds = fb.half_fold([0.1, 0.2]), np.zeros((2, 4))
    with pytest.raises(FoldInputError, match=r'panel_frames: shape \(2, 3, 3, 3\)'):
        animation(pattern, read, frames[:, :3], folds)
    with pytest.raises(FoldInputError, match=r'fold_angles: shape \(2, 3\)'):
        animation(pattern, read, frames, folds[:, :3])
    bent = copy.deepcopy(frames)
    bent[1, 2, 0, 0] += 0.1
    with pytest.raises(FoldInputError, match=r'panel_frames\[1, 2\]: not a rotation'):
        animation(pattern, read, bent, folds)
    with pytest.raises(FoldInputError, match=r'frame_stride: 0 must be a positive integer'):
        animation(pattern, read, frames, folds, frame_stride=0)
    with pytest.raises(FoldInputError, match=r'cannot write: .*strict JSON'):
        write_fold(tmp_path / 'nan.fold', {'edges_foldAngle': [float('nan')]})
    assert json.loads(json.dumps(animation(pattern, read, frames, folds)))


def test_frame_classes_that_are_no_list_name_no_class():
    doc = base_90x4()
    doc['frame_classes'] = None
    assert frames_with_class(read_fold(doc), 'foldedForm') == []
    doc['frame_classes'] = 3
    assert frames_with_class(read_fold(doc), 'creasePattern') == []
