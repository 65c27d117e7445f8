"""A picture of a folding: the crease pattern (mountain red, valley blue, flat facets (F)
green and dashed, unassigned creases grey, border black) beside a few frames of the folding
in 3D, drawn from a FOLD animation
(:func:`~fold_planner.patterns.vertex_pattern.animation_document`).  matplotlib is imported
only here, when a picture is asked for."""

from typing import Any, Dict, Optional

import numpy as np

from fold_planner.errors import FoldInputError

#: Line colours of the crease pattern by assignment.
COLOURS = {'M': '#d62728', 'V': '#1f57c4', 'F': '#2ca02c', 'B': 'black'}
_OTHER = '#999999'
#: Line styles by assignment (solid for the others).
STYLES = {'F': '--'}
#: Frames of the folding drawn beside the crease pattern.
FRAMES = 4


def _crease_pattern(ax, doc: Dict[str, Any]) -> None:
    """The flat pattern, its edges coloured by assignment."""
    xy = np.asarray(doc['vertices_coords'], dtype=float)[:, :2]
    for (u, v), letter in zip(doc['edges_vertices'], doc.get('edges_assignment') or ()):
        ax.plot(*xy[[u, v]].T, color=COLOURS.get(letter, _OTHER),
                linestyle=STYLES.get(letter, '-'), linewidth=1.6 if letter in 'MV' else 1.0)
    ax.set_aspect('equal')
    ax.set_axis_off()
    ax.set_title('crease pattern (M red, V blue, F green dashed)')


def _folded(ax, doc: Dict[str, Any], frame: Dict[str, Any]) -> None:
    """One frame's faces in 3D, on equal axes."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    xyz = np.asarray(frame['vertices_coords'], dtype=float)
    faces = [xyz[f] for f in doc['faces_vertices']]
    ax.add_collection3d(Poly3DCollection(faces, facecolor='#f2c46d', edgecolor='#444444',
                                         linewidth=0.4, alpha=0.9))
    centre, half = xyz.mean(axis=0), max(float(np.ptp(xyz, axis=0).max()) / 2, 1e-9)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()
    time = frame.get('frame_fold_planner:time')
    ax.set_title('' if time is None else f't = {time:.2f} s')


def draw(animation: Dict[str, Any], path: str, frames: int = FRAMES,
         field: Optional[str] = '--png') -> None:
    """Draw a FOLD animation (frame 0 the flat pattern, ``file_frames`` the folding) to a
    PNG file at ``path``: the crease pattern and ``frames`` frames evenly spread.

    Raises
    ------
    FoldInputError
        ``path`` cannot be written (the message names ``field``).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    steps = animation.get('file_frames') or [animation]
    picked = np.unique(np.linspace(0, len(steps) - 1, frames).round().astype(int))
    figure = plt.figure(figsize=(3.2 * (len(picked) + 1), 3.4))
    _crease_pattern(figure.add_subplot(1, len(picked) + 1, 1), animation)
    for k, index in enumerate(picked):
        _folded(figure.add_subplot(1, len(picked) + 1, k + 2, projection='3d'), animation,
                steps[index])
    figure.tight_layout()
    try:
        figure.savefig(path, dpi=90, format='png')
    except OSError as err:
        raise FoldInputError(f'{field}: cannot write {path}: {err.strerror or err}') from None
    finally:
        plt.close(figure)
