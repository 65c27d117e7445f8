"""Systems built on the engine: single-vertex folds, planar and spatial loops."""
