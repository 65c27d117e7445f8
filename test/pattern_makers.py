"""Crease patterns generated for the tests (the package's generators)."""

from fold_planner.patterns.generators import fold_document, miura, waterbomb

__all__ = ['fold_document', 'miura', 'waterbomb']
