"""The construction-tree engine of Theorem 1: trees, DStretch, sampling, placement."""
