"""Crease patterns: FOLD files in and out, assignments, collision tests of folded states."""
