"""The CLI as a user runs it: ``python -m fold_planner`` in a subprocess."""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import PAPER_TREE
from fold_planner.cli import main


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'fold_planner', *args], capture_output=True,
                          text=True, timeout=120)


def test_sample_json_shape_and_validity():
    out = run('sample', '--count', '4', '--seed', '1', '--tree', PAPER_TREE, '--json')
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    fold = data['fold']
    assert np.allclose(np.degrees(fold['sector_angles']), [45, 30, 65, 50, 70, 100])
    assert fold['triangles'] == [[1, 3, 5], [1, 2, 3], [3, 4, 5], [0, 1, 5]]
    assert fold['diagonals'] == [[1, 3], [3, 5], [1, 5]]
    assert len(data['deformations']) == 4
    for d in data['deformations']:
        p = np.array(d['crease_directions'])
        sides = np.arccos(np.clip(np.sum(p * np.roll(p, -1, 0), axis=-1), -1, 1))
        assert np.allclose(sides, fold['sector_angles'], atol=1e-9)
        assert len(d['diagonals']) == 3 and len(d['signs']) == 4 and len(d['fold_angles']) == 6
        assert d['singular_triangles'] == []


def test_fk_flat_and_table_output():
    out = run('fk', '--tree', PAPER_TREE, '--diagonals-deg', '95,120,145', '--signs', '+,+,+,+',
              '--json')
    d = json.loads(out.stdout)['deformations'][0]
    assert np.abs(d['fold_angles']).max() < 1e-12 and d['singular_triangles'] == [0, 1, 2, 3]
    table = run('fk', '--diagonals-deg', '60,60,80', '--signs=-,-,-,+')
    assert table.returncode == 0 and 'fold angles (deg)' in table.stdout


def test_stretch_reports_ranges_centre_and_matrix():
    out = run('stretch', '--tree', PAPER_TREE, '--json')
    data = json.loads(out.stdout)
    assert np.allclose(np.degrees(data['ranges']), [[35, 95], [20, 120], [55, 145]])
    a, b = np.array(data['A']), np.array(data['b'])
    assert np.all(a @ np.array(data['chebyshev_center']) <= b)
    assert 'Chebyshev centre' in run('stretch').stdout
    rows, cols, values = np.array(data['A_nonzeros']).T
    dense = np.zeros_like(a)
    dense[rows.astype(int), cols.astype(int)] = values
    assert np.array_equal(dense, a)


def test_stretch_of_a_wide_fold_gives_the_nonzeros_only(capsys):
    n = 150
    angles = ','.join([f'{(2 * np.pi - 0.2) / n:.12f}'] * n)
    assert main(['stretch', '--sector-angles', angles, '--json']) == 0
    data = json.loads(capsys.readouterr().out)
    assert 'A' not in data
    rows, cols, values = np.array(data['A_nonzeros']).T
    a = np.zeros((len(data['b']), n - 3))
    a[rows.astype(int), cols.astype(int)] = values
    assert np.all(a @ np.array(data['chebyshev_center']) <= np.array(data['b']))
    assert main(['stretch', '--sector-angles', angles]) == 0
    assert 'nonzeros (--json lists them)' in capsys.readouterr().out


@pytest.mark.parametrize('args', [
    ['sample', '--sector-angles', 'nan,1,1,1'],
    ['sample', '--sector-angles-deg', '100,100,190,30'],
    ['sample', '--sector-angles', '1,2'],
    ['sample', '--sector-angles-deg', '170,10,10,10'],
    ['sample', '--tree', '0,1,2;0,1,3'],
    ['fk', '--diagonals-deg', '10,10,10', '--signs', '+,+,+,+'],
    ['fk', '--diagonals-deg', '60,60,80', '--signs', '+,+'],
    ['fk', '--diagonals-deg', '60,60,80', '--signs', '+,x,+,+'],
    ['fk', '--diagonals', 'a,b,c', '--signs', '+,+,+,+'],
    ['sample', '--count', '0'],
    ['sample', '--seed', '-1'],
    ['sample', '--method', 'newton'],
    ['sample', '--signs', '+,0,+,+'],
    ['teleport'],
])
def test_bad_input_exits_2_with_one_line(args):
    out = run(*args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and 'Traceback' not in out.stderr


def test_plan_the_paper_query_as_a_linkage_and_refuse_it_as_paper():
    query = ('plan', '--tree', PAPER_TREE, '--start-diagonals-deg', '60,60,80',
             '--start-signs=+,-,-,-', '--goal', 'flat', '--method', 'manhattan', '--json')
    out = run(*query, '--linkage')
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert [s['tree'] for s in data['segments']] == [data['fold']['tree']] * 3
    assert np.abs(np.angle(np.exp(1j * np.array(data['waypoints'][-1]['fold_angles'])))).max() \
        < 1e-9
    refused = run(*query)
    assert refused.returncode == 2 and 'start: panels 2 and 4 intersect' in refused.stderr


def test_plan_of_a_90x4_vertex_to_flat_is_sane():
    out = run('plan', '--sector-angles-deg', '90,90,90,90', '--start-diagonals-deg', '100',
              '--start-signs=+,+', '--goal', 'flat', '--json')
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    points = data['trajectory']['points']
    assert points[-1]['positions'] == [0.0, 0.0, 0.0, 0.0]
    steps = np.abs(np.diff([p['positions'] for p in points], axis=0))
    assert steps.max() < 0.03 and data['duration'] <= 2 * data['time_optimal_bound']


def test_an_echoed_argument_with_line_breaks_stays_one_line(capsys):
    from fold_planner.cli import main
    assert main(['plan', 'h\x0bx\ny', '1,1,1']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and err.startswith('error: ') and '\\x0b' in err
