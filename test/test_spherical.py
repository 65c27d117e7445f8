"""Spherical geometry checked against brute force and classical formulas."""

import numpy as np

from fold_planner.geometry.spherical import (apex_angle, central_angle, place_third_vertex,
                                             spherical_sum, third_side_interval, triangle_slacks)


def test_spherical_sum_is_the_largest_third_side():
    rng = np.random.default_rng(0)
    b1, b2 = rng.uniform(0, np.pi, (2, 1000))
    s = spherical_sum(b1, b2)
    assert np.all((s >= 0) & (s <= np.pi))
    # third side c is feasible iff triangle_slacks >= 0; the largest feasible c is s
    assert np.all(triangle_slacks(s, b1, b2) >= -1e-12)
    assert np.all(np.min(triangle_slacks(s + 1e-6, b1, b2), axis=-1) < 0)


def test_third_side_interval_matches_brute_force():
    rng = np.random.default_rng(1)
    grid = np.linspace(0, 1, 41)
    for _ in range(200):
        lo1, hi1 = np.sort(rng.uniform(0, np.pi, 2))
        lo2, hi2 = np.sort(rng.uniform(0, np.pi, 2))
        y = lo1 + grid[:, None] * (hi1 - lo1)
        z = lo2 + grid[None, :] * (hi2 - lo2)
        lo, hi = third_side_interval(lo1, hi1, lo2, hi2)
        step = (hi1 - lo1 + hi2 - lo2) / 40 + 1e-12
        assert np.abs(y - z).min() - step <= lo <= np.abs(y - z).min() + 1e-12
        assert spherical_sum(y, z).max() - 1e-12 <= hi <= spherical_sum(y, z).max() + step


def test_apex_angle_matches_law_of_cosines_and_is_exact_when_singular():
    rng = np.random.default_rng(2)
    b, c = rng.uniform(0.1, 3.0, (2, 500))
    theta = rng.uniform(0.01, np.pi - 0.01, 500)
    a = np.arccos(np.cos(b) * np.cos(c) + np.sin(b) * np.sin(c) * np.cos(theta))
    assert np.allclose(apex_angle(a, b, c), theta, atol=1e-9)
    assert np.all(apex_angle(np.abs(b - c), b, c) == 0.0)
    assert np.allclose(apex_angle(np.full(3, 0.9), np.full(3, 0.4), np.full(3, 0.5)), np.pi)


def test_placement_reproduces_sides_and_sign():
    rng = np.random.default_rng(3)
    a = rng.standard_normal((300, 3))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    b = rng.standard_normal((300, 3))
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    ab = central_angle(a, b)
    ac = rng.uniform(0.05, 3.0, 300)
    bc = np.clip(rng.uniform(np.abs(ab - ac), spherical_sum(ab, ac)), 0, np.pi)
    sign = rng.choice([-1, 1], 300)
    c = place_third_vertex(a, b, ab, ac, bc, sign)
    assert np.allclose(np.linalg.norm(c, axis=-1), 1.0)
    assert np.allclose(central_angle(a, c), ac, atol=1e-9)
    assert np.allclose(central_angle(b, c), bc, atol=1e-9)
    det = np.linalg.det(np.stack([a, b, c], axis=-2))
    assert np.all(np.sign(det) == sign)
