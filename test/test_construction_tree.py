"""Construction trees: fans, explicit triangulations and their validation."""

import numpy as np
import pytest

from fold_planner.errors import FoldInputError
from fold_planner.simplex.construction_tree import balanced, fan, make_tree
from conftest import PAPER_TREE, random_tree


def test_paper_tree_diagonals_in_order_of_appearance():
    tree = make_tree(PAPER_TREE, 6)
    assert tree.triangles.tolist() == [[1, 3, 5], [1, 2, 3], [3, 4, 5], [0, 1, 5]]
    assert tree.diagonals.tolist() == [[1, 3], [3, 5], [1, 5]]


@pytest.mark.parametrize('n', [3, 4, 5, 9, 40])
def test_fans_and_balanced_trees_are_triangulations(n):
    for tree in [fan(n, k) for k in range(n)] + [balanced(n)]:
        assert tree.triangles.shape == (n - 2, 3) and tree.diagonals.shape == (n - 3, 2)
        assert sum(len(level) for level in tree.levels) == n - 2
        # every triangle's placement is a cyclic rotation of its sorted vertices
        for tri, (a, b, c) in zip(tree.triangles, tree.placement):
            rot = list(tri) * 2
            assert [a, b, c] in [rot[s:s + 3] for s in range(3)]
    assert len(balanced(1000).levels) <= 11


def test_fan_anchor_k_uses_diagonals_from_k():
    tree = make_tree('fan:3', 7)
    assert all(3 in d for d in tree.diagonals.tolist())


def test_random_trees_round_trip_through_spec():
    rng = np.random.default_rng(0)
    for n in range(3, 30):
        spec = random_tree(rng, n)
        tree = make_tree(spec, n)
        assert make_tree(tree.spec, n).triangles.tolist() == tree.triangles.tolist()


@pytest.mark.parametrize('spec, text', [
    ('1,3,5;1,2,3;3,4,5', '4 triangles'),
    ('0,1,2;0,2,3;0,3,4;1,3,5', 'side'),
    ('0,1,2;1,2,3;0,3,4;0,4,5', 'side'),
    ('0,1,2;0,2,3;0,2,3;0,4,5', 'twice'),
    ('0,1,9;0,2,3;0,3,4;0,4,5', 'crease indices'),
    ('0,2,4;1,2,3;0,1,2;3,4,5', 'side'),
    ('fan:7', 'anchor'),
    ('spiral', 'neither'),
])
def test_bad_trees_are_rejected_naming_the_field(spec, text):
    with pytest.raises(FoldInputError, match='tree') as err:
        make_tree(spec, 6)
    assert text in str(err.value)


def test_crossing_diagonals_are_rejected():
    with pytest.raises(FoldInputError, match='cross|side'):
        make_tree('0,1,2;0,2,4;2,3,4;1,3,5', 6)
