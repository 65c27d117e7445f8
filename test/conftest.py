"""Shared fixtures: random folds built with seeded generators."""

import numpy as np
import pytest

from fold_planner import SingleVertexFold

PAPER_DEG = (45, 30, 65, 50, 70, 100)
PAPER_TREE = '1,3,5;1,2,3;3,4,5;5,0,1'


def random_sector_angles(rng: np.random.Generator, n: int, developable: bool) -> np.ndarray:
    """Sector angles whose spherical polygon closes, rad.

    Developable folds sum to 2 pi.  Conical ones scale the sum into
    ``(0.5, 1.9) pi``.  Every angle stays below pi and the closure condition
    ``alpha[i] <= sum of the others`` is kept with margin.
    """
    while True:
        alpha = rng.uniform(0.3, 1.0, n)
        total = 2 * np.pi if developable else rng.uniform(0.5, 1.9) * np.pi
        alpha *= total / alpha.sum()
        if np.all(alpha < np.pi - 0.05) and np.all(alpha < (total - alpha) - 0.05):
            return alpha


def random_tree(rng: np.random.Generator, n: int) -> str:
    """A random triangulation as a tree string (ear clipping in random order)."""
    ring = list(range(n))
    tris = []
    while len(ring) > 3:
        k = int(rng.integers(len(ring)))
        a, b, c = ring[k - 1], ring[k], ring[(k + 1) % len(ring)]
        tris.append(','.join(map(str, sorted((a, b, c)))))
        ring.pop(k)
    tris.append(','.join(map(str, sorted(ring))))
    return ';'.join(tris)


def fold_cases(seed: int, count: int, n_max: int = 60):
    """``count`` folds of n = 3..n_max, alternating developable / conical and tree kinds."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        developable = k % 2 == 1      # a developable 3-crease vertex is flat only: conical
        n = int(rng.integers(3 + developable, n_max + 1)) if k > 2 else 3 + k
        tree = ['fan:0', f'fan:{int(rng.integers(n))}', random_tree(rng, n)][k % 3]
        fold = None
        while fold is None:
            try:
                fold = SingleVertexFold(random_sector_angles(rng, n, developable), tree)
            except ValueError:
                fold = None
        cases.append(fold)
    return cases


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def closure_error(sector_angles, fold_angles) -> float:
    """Equation (1): max deviation from I of the ordered product of rotations about the flat
    crease directions by the fold angles; 0 when the loop of a developable fold closes."""
    flat = np.concatenate([[0.0], np.cumsum(sector_angles)[:-1]])
    product = np.eye(3)
    for c, rho in zip(flat, fold_angles):
        product = product @ rotation(np.array([np.cos(c), np.sin(c), 0.0]), rho)
    return float(np.abs(product - np.eye(3)).max())


@pytest.fixture
def paper_fold() -> SingleVertexFold:
    return SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE)


def chain_closure_error(sector_angles, fold_angles) -> float:
    """Loop closure of any vertex, developable or not, from sector and fold angles only.

    Walking round the apex, panel ``i``'s frame (x = crease ``i``, z = normal) follows
    from panel ``i - 1``'s by a turn of ``alpha[i - 1]`` about z and a fold of ``rho[i]``
    about the new x; after n panels the frame must come back: max deviation from I.
    """
    n = len(sector_angles)
    product = np.eye(3)
    for i in range(1, n + 1):
        a, rho = sector_angles[i - 1], fold_angles[i % n]
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        fold = np.array([[1, 0, 0], [0, np.cos(rho), -np.sin(rho)],
                         [0, np.sin(rho), np.cos(rho)]])
        product = product @ turn @ fold
    return float(np.abs(product - np.eye(3)).max())
