"""Geometry of the simplices: spherical and Euclidean."""
