"""Crease patterns generated for the tests (the package's generators)."""

from fold_planner.patterns.generators import (bird_tree, fold_document, huffman_grid, miura,
                                              waterbomb)

__all__ = ['bird_tree', 'fold_document', 'huffman_grid', 'miura', 'waterbomb']
