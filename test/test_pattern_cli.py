"""FOLD files through the CLI as a user runs it: pattern info, pattern plan, the animation.

The bases are built from geometry in test/fold_bases.py; the animation written by
``pattern plan`` is read back and checked frame by frame from its own 3D coordinates.
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fold_bases as fb
from fold_planner.patterns.fold_format import read_fold


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'fold_planner', *args], capture_output=True,
                          text=True, timeout=120)


def write(tmp_path, doc: dict, name: str = 'in.fold') -> str:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def test_info_lists_creases_edges_and_targets(tmp_path):
    path = write(tmp_path, fb.waterbomb_base(plane='y0', noise=3e-6, seed=1))
    out = run('pattern', 'info', path, '--json')
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert info['n'] == 6 and info['assignment'] == 'VMMVMM' and info['flat_foldable']
    assert np.allclose(np.degrees(info['sector_angles']), [45, 90, 45, 45, 90, 45], atol=1e-3)
    assert np.allclose(np.degrees(info['target_fold_angles']), [180, -180, -180, 180, -180,
                                                                -180])
    table = run('pattern', 'info', path)
    assert table.returncode == 0 and 'FOLD edge' in table.stdout


@pytest.mark.parametrize('base, plane', [('waterbomb', 'xy'), ('square', 'y0'),
                                         ('waterbomb_reverse', 'y0_flipped')])
def test_plan_to_the_target_writes_a_valid_animation(tmp_path, base, plane):
    build = {'waterbomb': fb.waterbomb_base, 'square': fb.square_base,
             'waterbomb_reverse': lambda **k: fb.waterbomb_base(reverse=True, **k)}[base]
    doc = build(plane=plane, triangulate=True)
    path, out_path = write(tmp_path, doc), str(tmp_path / 'out.fold')
    out = run('pattern', 'plan', path, '--goal', 'target', '--out', out_path, '--json')
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary['reached'] and summary['target_error_deg'] <= 1e-9
    assert summary['duration'] <= 2 * summary['time_optimal_bound']
    written = json.loads(pathlib.Path(out_path).read_text())
    assert 'animation' in written['file_classes']
    assert len(written['file_frames']) == summary['frames']
    edges = np.array(doc['edges_vertices'])
    flat = read_fold(out_path)
    lengths = np.linalg.norm(np.diff(flat.vertices_coords[edges], axis=1), axis=-1)
    letters = np.array(doc['edges_assignment'])
    target = np.nan_to_num(np.array(doc['edges_foldAngle'], dtype=float))
    previous = np.zeros(len(edges))
    for k in range(1, summary['frames'] + 1):
        frame = read_fold(out_path, frame=k)
        xyz = frame.vertices_coords
        assert written['file_frames'][k - 1]['frame_classes'] == ['foldedForm']
        again = np.linalg.norm(np.diff(xyz[edges], axis=1), axis=-1)
        assert np.abs(again - lengths).max() < 1e-9                       # rigid faces
        angles = np.degrees(frame.edges_fold_angle)
        measured = np.degrees(fb.dihedral_angles(xyz, edges.tolist(), doc['faces_vertices']))
        inner = np.abs(np.abs(angles) - 180) > 1e-6
        assert np.abs(angles - measured)[inner].max(initial=0) < 1e-6
        assert np.all(angles[letters == 'M'] <= 1e-9) and np.all(angles[letters == 'V'] >= -1e-9)
        assert np.all(angles[letters == 'F'] == 0) and np.abs(angles).max() <= 180
        assert np.abs(angles - previous).max() <= np.degrees(0.05) + 1e-9
        previous = angles
    assert np.abs(previous - target).max() < 1e-9          # the last frame is the target


def test_goal_by_fold_edge_and_flat(tmp_path):
    doc = fb.vertex_90x4('UVUV', [0, 180, 0, 180])
    path = write(tmp_path, doc)
    out = run('pattern', 'plan', path, '--goal-fold-angles-deg', '0:0,1:180,2:0,3:180', '--out',
              str(tmp_path / 'a.fold'), '--json')
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)['reached']
    out = run('pattern', 'plan', path, '--goal', 'flat', '--out', str(tmp_path / 'b.fold'))
    assert out.returncode == 0 and 'reached: True' in out.stdout


@pytest.mark.parametrize('args, text', [
    (('--goal', 'target'), '--out'),
    (('--out', 'x.fold'), 'goal: give exactly one'),
    (('--goal-fold-angles-deg', '9:90', '--out', 'x.fold'), 'edge 9'),
])
def test_bad_pattern_requests_exit_2_with_one_line(tmp_path, args, text):
    path = write(tmp_path, fb.vertex_90x4('UVUV', [0, 180, 0, 180]))
    out = run('pattern', 'plan', path, *args)
    assert out.returncode == 2 and out.stdout == ''
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and text in lines[0]


def test_impossible_targets_say_why(tmp_path):
    maekawa = write(tmp_path, fb.vertex_90x4('UVUM', [0, 180, 0, -180]), 'm.fold')
    out = run('pattern', 'plan', maekawa, '--goal', 'target', '--out', str(tmp_path / 'o.fold'))
    assert out.returncode == 2 and 'Maekawa' in out.stderr
    missing = write(tmp_path, fb.vertex_90x4('UUUU'), 'n.fold')
    out = run('pattern', 'plan', missing, '--goal', 'target', '--out', str(tmp_path / 'o.fold'))
    assert out.returncode == 2 and 'edges_foldAngle' in out.stderr


def test_fk_at_a_super_singular_diagonal_exits_2():
    out = run('fk', '--sector-angles-deg', '90,90,90,90', '--diagonals-deg', '180',
              '--signs=0,0')
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and 'super-singular' in lines[0]
    assert 'diagonals[0] (0,2)' in lines[0]


def test_info_of_a_pattern_with_many_vertices(tmp_path):
    from pattern_makers import miura
    path = write(tmp_path, miura(4, 4), 'miura.fold')
    out = run('pattern', 'info', path, '--json')
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert info['interior_vertices'] == 9 and info['creases'] == 24
    doc = read_fold(path)
    edges = info['crease_edges']                  # the FOLD edges that fold, M or V here
    assert len(edges) == 24 and info['assignment'] == ''.join(doc.edges_assignment[edges])
    assert set(info['assignment']) == {'M', 'V'}
    assert info['exact_couplings'] + info['numerical_couplings'] == 12
    assert info['dof_at_flat'] == 1
    assert len(info['vertices']) == 9 and all(v['n'] == 4 for v in info['vertices'])
    table = run('pattern', 'info', path)
    assert table.returncode == 0 and table.stdout.startswith('9 interior vertices')
    single = run('pattern', 'info', write(tmp_path, fb.vertex_90x4('UVUV')), '--json')
    assert json.loads(single.stdout)['interior_vertices'] == 1
    tree = run('pattern', 'info', path, '--tree', 'fan:1')      # no silent no-op
    lines = tree.stderr.strip().splitlines()
    assert tree.returncode == 2 and len(lines) == 1 and lines[0].startswith('error: --tree:')


@pytest.mark.parametrize('maker, degrees', [('miura', 100), ('waterbomb', 30)])
def test_plan_of_many_vertices_writes_a_rigid_animation(tmp_path, maker, degrees):
    """Miura-ori (1 DOF) and the waterbomb tessellation (every vertex super-singular at
    flat, many free modes), 6 interior vertices each."""
    import pattern_makers
    from fold_planner.patterns import pattern_kinematics as pk
    from fold_planner.patterns.crease_pattern import crease_pattern
    source = {'miura': lambda: pattern_makers.miura(3, 4),
              'waterbomb': lambda: pattern_makers.waterbomb(2, 2)}[maker]()
    path = write(tmp_path, source, f'{maker}.fold')
    pattern = crease_pattern(read_fold(path))
    edge = int(pattern.vertices[0].edges[0])
    sign = 1 if pattern.doc.edges_assignment[edge] == 'V' else -1
    out = run('pattern', 'plan', path, '--goal-fold-angles-deg', f'{edge}:{sign * degrees}',
              '--max-velocity', '0.5', '--out', str(tmp_path / 'o.fold'), '--json')
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report['reached'] and report['interior_vertices'] == 6
    assert 0 < report['time_optimal_bound'] <= report['duration']
    # Miura-ori: 1; the waterbomb: its 29 creases less 3 per vertex (as next to flat)
    assert report['dof_at_end'] == (1 if maker == 'miura' else 29 - 3 * 6)
    with open(tmp_path / 'o.fold', encoding='utf-8') as stream:
        frames = json.load(stream)['file_frames']
    assert len(frames) == report['frames'] >= 2
    times = [f['frame_fold_planner:time'] for f in frames]
    assert np.all(np.diff(times) > 0) and times[-1] == pytest.approx(report['duration'])
    flat = np.array(source['vertices_coords'])
    angles = np.radians([f['edges_foldAngle'] for f in frames])
    assert np.abs(np.diff(angles, axis=0)).max() <= 0.05 + 1e-12
    for k in (1, len(frames) // 2, len(frames)):
        doc = read_fold(str(tmp_path / 'o.fold'), frame=k)          # FOLD round trip
        xyz = doc.vertices_coords
        for face in source['faces_vertices']:
            d3 = np.linalg.norm(xyz[face][:, None] - xyz[face][None], axis=-1)
            d2 = np.linalg.norm(flat[face][:, None] - flat[face][None], axis=-1)
            assert np.abs(d3 - d2).max() < 1e-9
        measured = pk.measured_fold_angles(pattern, xyz)
        assert np.abs(measured - doc.edges_fold_angle[pattern.creases]).max() < 1e-9
    assert frames[-1]['edges_foldAngle'][edge] == pytest.approx(sign * degrees, abs=1e-9)
    wrong = run('pattern', 'plan', path, '--goal-fold-angles-deg', f'{edge}:{-sign * degrees}',
                '--out', str(tmp_path / 'x.fold'))
    assert wrong.returncode == 2 and wrong.stderr.count('\n') == 1
    assert 'breaks its assignment' in wrong.stderr
    still = run('pattern', 'plan', path, '--goal', 'flat', '--out', str(tmp_path / 'f.fold'))
    assert still.returncode == 0 and 'reached: True' in still.stdout


def test_a_plan_that_stops_writes_the_path_to_the_furthest_configuration(tmp_path):
    """Three squares in a row, both hinges to 150 deg: the outer squares meet at 120 deg.
    The plan exits 2 with one line saying so, and writes the valid part of the path."""
    from pattern_makers import squares_in_a_row
    path = write(tmp_path, squares_in_a_row(), 'squares.fold')
    hinges = [e for e, (u, v) in enumerate(read_fold(path).edges_vertices) if {u, v} in
              ({1, 5}, {2, 6})]
    goal = ','.join(f'{e}:150' for e in hinges)
    out = run('pattern', 'plan', path, '--goal-fold-angles-deg', goal,
              '--out', str(tmp_path / 'o.fold'))
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and out.stdout == '' and len(lines) == 1
    assert 'penetrate' in lines[0] and 'furthest configuration reached' in lines[0]
    assert f"written to {tmp_path / 'o.fold'}" in lines[0]
    with open(tmp_path / 'o.fold', encoding='utf-8') as stream:
        frames = json.load(stream)['file_frames']
    last = np.array(frames[-1]['edges_foldAngle'])[hinges]
    assert np.all((last <= 120) & (last > 115))
    angles = np.radians([f['edges_foldAngle'] for f in frames])
    assert np.abs(np.diff(angles, axis=0)).max() <= 0.05 + 1e-12


def test_plan_draws_a_picture_when_asked(tmp_path):
    from pattern_makers import miura
    path = write(tmp_path, miura(2, 3), 'miura.fold')
    from fold_planner.patterns.crease_pattern import crease_pattern
    pattern = crease_pattern(read_fold(path))
    edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
    picture = tmp_path / 'fold.png'
    out = run('pattern', 'plan', path, '--goal-fold-angles-deg', f'{edge}:90',
              '--out', str(tmp_path / 'o.fold'), '--png', str(picture))
    assert out.returncode == 0, out.stderr
    from PIL import Image
    with Image.open(picture) as image:
        assert image.format == 'PNG' and image.size[0] > 2 * image.size[1] > 200
        pixels = np.asarray(image.convert('RGB'), dtype=int)
    red = (pixels[..., 0] > 180) & (pixels[..., 1] < 90) & (pixels[..., 2] < 90)
    blue = (pixels[..., 2] > 150) & (pixels[..., 0] < 80)
    assert red.sum() > 50 and blue.sum() > 50          # mountains and valleys drawn
    bad = run('pattern', 'plan', path, '--goal-fold-angles-deg', f'{edge}:90',
              '--out', str(tmp_path / 'o.fold'), '--png', str(tmp_path / 'no' / 'x.png'))
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith('error: --png:')


@pytest.mark.parametrize('exact', [False, True])
def test_sample_draws_valid_configurations_of_many_vertices(tmp_path, exact):
    """A Miura-ori 3x3 (numerical couplings: solved) and the example bird-base-like tree
    (all exact: drawn with no equation solving, coupling residual at rounding)."""
    from pattern_makers import miura
    from scipy.spatial.transform import Rotation
    from fold_planner.patterns import pattern_kinematics as pk
    from fold_planner.patterns.crease_pattern import crease_pattern
    from fold_planner.patterns.face_collision import penetrations
    path = str(pathlib.Path(__file__).parents[1] / 'examples' / 'bird_tree.fold') if exact \
        else write(tmp_path, miura(3, 3, gamma=np.radians(70)), 'miura.fold')
    pattern = crease_pattern(read_fold(path))
    out = run('pattern', 'sample', path, '--count', '4', '--seed', '2', '--json')
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report['crease_edges'] == pattern.creases.tolist() and len(report['samples']) == 4
    assert report['exact'] is exact
    assert max(s['coupling_residual'] for s in report['samples']) < (1e-12 if exact else 1e-9)
    letters = pattern.doc.edges_assignment[pattern.creases]
    tree = pk.panel_tree(pattern)
    for sample in report['samples']:
        rho = np.zeros(len(pattern.doc.edges_vertices))
        rho[pattern.creases] = sample['fold_angles']
        rot, shift = pk.panel_poses(pattern, rho, tree)
        # every face placed by its own pose puts each vertex where its other faces do
        where = {}
        for f, face in enumerate(pattern.doc.faces_vertices):
            p = pattern.panels[f]
            for v in face:
                x = rot[p] @ pattern.doc.flat_coords[v] + shift[p]
                assert np.linalg.norm(where.setdefault(v, x) - x) < 1e-9
        coords = np.array([where[v] for v in range(len(where))])
        assert np.abs(pk.measured_fold_angles(pattern, coords)
                      - rho[pattern.creases]).max() < 1e-9
        assert np.all(rho[pattern.creases][letters == 'M'] <= 1e-12)
        assert np.all(rho[pattern.creases][letters == 'V'] >= -1e-12)
        assert not len(penetrations(pattern, coords))
        assert Rotation.from_matrix(rot).magnitude().max() > 0.05        # not flat
    bad = run('pattern', 'sample', path, '--count', '0')
    lines = bad.stderr.strip().splitlines()
    assert bad.returncode == 2 and len(lines) == 1 and lines[0].startswith('error: --count:')


def test_plan_of_an_all_exact_pattern_to_its_target_is_exact(tmp_path):
    """examples/bird_tree.fold (every coupling exact) to its target: the exact path, every
    frame rigid in 3D with the file's creases, the shared creases agreeing to rounding."""
    from fold_planner.patterns import pattern_kinematics as pk
    from fold_planner.patterns.crease_pattern import crease_pattern
    path = str(pathlib.Path(__file__).parents[1] / 'examples' / 'bird_tree.fold')
    out = run('pattern', 'plan', path, '--goal', 'target', '--out', str(tmp_path / 'o.fold'),
              '--json')
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report['reached'] and report['coupling_residual'] < 1e-12
    pattern = crease_pattern(read_fold(path))
    frames = json.loads((tmp_path / 'o.fold').read_text())['file_frames']
    assert len(frames) == report['frames'] > 10
    for frame in frames[::10]:
        xyz = np.array(frame['vertices_coords'])
        measured = pk.measured_fold_angles(pattern, xyz)
        assert np.abs(np.degrees(measured)
                      - np.array(frame['edges_foldAngle'])[pattern.creases]).max() < 1e-7
