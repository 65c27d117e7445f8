"""Crease patterns generated for the tests (the package's generators), and three unit
squares hinged in a row by two valley creases (FOLD edges 3 and 5): folding both alike, the
outer squares meet at 120 deg (an equilateral prism)."""

import numpy as np

from fold_planner.patterns.generators import (bird_tree, fold_document, huffman_grid, miura,
                                              waterbomb)

__all__ = ['bird_tree', 'fold_document', 'huffman_grid', 'miura', 'squares_in_a_row',
           'waterbomb']


def squares_in_a_row() -> dict:
    """The FOLD document of the module docstring's three squares."""
    coords = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [0, 1], [1, 1], [2, 1], [3, 1]])
    return fold_document(coords, [[0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6]], lambda u, v: 'V')
