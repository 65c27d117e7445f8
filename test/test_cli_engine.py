"""The engine's CLI as a user runs it: ``loop sample|fk|stretch`` and ``--approach
tetrahedra``, in a subprocess; checked from the printed points alone."""

import json

import numpy as np
import pytest

from fold_planner.cli import main
from test_cli import run


def _json(*args: str) -> dict:
    out = run(*args, '--json')
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


@pytest.mark.parametrize('space', ['--planar', '--spatial'])
def test_loop_samples_close_with_the_link_lengths(space):
    lengths = [1.0, 1.5, 0.8, 1.2, 1.1, 0.9]
    data = _json('loop', 'sample', space, '--lengths', ','.join(map(str, lengths)),
                 '--tree', 'fan:2', '--count', '5', '--seed', '3')
    assert data['loop']['kind'] == space[2:] and data['loop']['tree'] == 'fan:2'
    for d in data['deformations']:
        p = np.array(d['points'])
        assert p.shape == (6, 2 if space == '--planar' else 3)
        assert np.allclose(np.linalg.norm(np.roll(p, -1, 0) - p, axis=-1), lengths, atol=1e-9)
        for (i, k), length in zip(data['loop']['diagonals'], d['diagonals']):
            assert np.isclose(np.linalg.norm(p[k] - p[i]), length, atol=1e-9)
        assert len(d['signs' if space == '--planar' else 'dihedrals']) == (
            4 if space == '--planar' else 3)


def test_loop_fk_and_stretch_of_a_four_bar():
    data = _json('loop', 'stretch', '--planar', '--lengths', '1,3,2.5,2.2')
    assert np.allclose(data['ranges'], [[2.0, 4.0]])        # [max(2, 0.3), min(4, 4.7)]
    d = _json('loop', 'fk', '--planar', '--lengths', '1,3,2.5,2.2', '--diagonals', '3',
              '--signs=+,-')['deformations'][0]
    p = np.array(d['points'])
    assert np.isclose(np.linalg.norm(p[2] - p[0]), 3.0)
    u, v, w = p[1] - p[0], p[2] - p[0], p[3] - p[0]
    det = u[0] * v[1] - u[1] * v[0], v[0] * w[1] - v[1] * w[0]
    assert np.sign(det).tolist() == [1, -1]
    table = run('loop', 'fk', '--spatial', '--lengths', '1,1,1,1,1', '--diagonals', '1.2,1.3',
                '--dihedrals-deg', '90,180')
    assert table.returncode == 0 and 'dihedrals (deg)   90.0000  180.0000' in table.stdout


def test_tetrahedra_approach_matches_the_spherical_one():
    tet = _json('sample', '--approach', 'tetrahedra', '--radii', '1,2,1,2,1,2', '--count', '3',
                '--seed', '4')
    for d in tet['deformations']:
        p = np.array(d['points'])
        assert np.allclose(np.linalg.norm(p, axis=-1), [1, 2, 1, 2, 1, 2], atol=1e-9)
        for (i, k), squared in zip(tet['fold']['diagonals'], d['squared_diagonals']):
            assert np.isclose(np.sum((p[k] - p[i]) ** 2), squared, atol=1e-9)
        sph = _json('fk', '--diagonals', ','.join(map(repr, d['diagonals'])),
                    '--signs=' + ','.join(map(str, d['signs'])))['deformations'][0]
        assert np.allclose(sph['crease_directions'], d['crease_directions'], atol=1e-9)
        again = _json('fk', '--approach', 'tetrahedra', '--radii', '1,2,1,2,1,2',
                      '--squared-diagonals', ','.join(map(repr, d['squared_diagonals'])),
                      '--signs=' + ','.join(map(str, d['signs'])))['deformations'][0]
        assert np.allclose(again['points'], p, atol=1e-9)


@pytest.mark.parametrize('args, field', [
    (('loop', 'sample', '--planar', '--lengths', '1,5,1'), 'lengths'),
    (('loop', 'sample', '--planar', '--lengths', '1,-1,1'), 'lengths'),
    (('loop', 'sample', '--lengths', '1,1,1'), '--planar'),
    (('loop', 'fk', '--planar', '--lengths', '1,1,1,1', '--diagonals', '3', '--signs=+,+'),
     'diagonals'),
    (('loop', 'fk', '--spatial', '--lengths', '1,1,1,1', '--diagonals', '1', '--signs=+,+'),
     '--dihedrals'),
    (('loop', 'fk', '--planar', '--lengths', '1,1,1,1', '--diagonals', '0', '--signs=+,+'),
     'length 0'),
    (('loop', 'sample', '--planar', '--lengths', '1,1,1', '--tree', 'fan:7'), 'tree'),
    (('sample', '--approach', 'tetrahedra', '--radii', '1,2'), 'radii'),
    (('sample', '--approach', 'tetrahedra', '--method', 'lp'), 'method'),
    (('sample', '--radii', '1,1,1,1,1,1'), '--radii'),
    (('fk', '--approach', 'tetrahedra', '--squared-diagonals', '9,9,9', '--signs=+,+,+,+'),
     'squared_diagonals'),
])
def test_bad_input_is_one_error_line_and_status_2(args, field, capsys):
    assert main(list(args)) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and field in lines[0], lines
