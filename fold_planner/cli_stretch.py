"""DStretch in the CLI's output: ranges, Chebyshev ball and the matrix ``A @ x <= b``."""

from typing import List

import numpy as np

from fold_planner.simplex.stretch import DStretch

#: Widest constraint matrix ``stretch`` prints (and gives as a dense ``A`` in JSON); wider
#: ones as their nonzeros only (``A_nonzeros``: row, column, value).
DENSE_COLUMNS = 100


def stretch_json(stretch: DStretch) -> dict:
    """Ranges, Chebyshev ball and ``A @ x <= b`` (dense ``A`` up to ``DENSE_COLUMNS``
    columns, always its nonzeros: row, column, value) of a polytope DStretch."""
    centre, radius = stretch.chebyshev_center
    a, b = stretch.matrix
    coo = a.tocoo()
    nonzeros = np.column_stack([coo.row, coo.col, coo.data]).tolist()
    return {'ranges': stretch.ranges.tolist(), 'chebyshev_center': centre.tolist(),
            'chebyshev_radius': radius,
            **({'A': a.toarray().tolist()} if a.shape[1] <= DENSE_COLUMNS else {}),
            'A_nonzeros': nonzeros, 'b': b.tolist()}


def stretch_lines(stretch: DStretch, scale: float, unit: str) -> List[str]:
    """Ranges, Chebyshev ball (values times ``scale``, in ``unit``) and ``A @ x <= b``."""
    centre, radius = stretch.chebyshev_center
    lines = [f'diagonal ranges ({unit}):']
    lines += [f'  ({i},{k}): [{lo:9.4f}, {hi:9.4f}]' for (i, k), (lo, hi)
              in zip(stretch.tree.diagonals, scale * stretch.ranges)]
    lines += [f'Chebyshev centre ({unit}): {" ".join(f"{v:9.4f}" for v in scale * centre)}  '
              f'radius {scale * radius:.4f}']
    a, b = stretch.matrix
    if a.shape[1] > DENSE_COLUMNS:
        size = f'{a.shape[0]} x {a.shape[1]}, {a.nnz} nonzeros'
        return lines + [f'A @ x <= b: {size} (--json lists them)']
    lines += [f'A @ x <= b (x in {stretch.kind.unit}):']
    return lines + [f'  {" ".join(f"{v:5.1f}" for v in row)} | {bi:9.6f}'
                    for row, bi in zip(a.toarray(), b)]
