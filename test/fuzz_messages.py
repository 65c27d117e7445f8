"""What a refusal of fold_planner must look like: one line that names a field or a reason.

A refusal is ``success: false`` with a message (node), or exit 2 with one ``error:`` line
(CLI).  It never reports an internal error, spans one line of at most ``MAX_MESSAGE``
characters and starts with the field it refuses (``goal.type: ...``, ``--max-velocity: ...``)
or a file, or says why the request has no answer.
"""

import re
from typing import Optional

from fold_planner_interfaces.action import ExecutePath
from fold_planner_interfaces.msg import Deformation, FoldGoal
from fold_planner_interfaces.srv import PlanPath, SampleDeformations, SetDeformation

#: Longest refusal message, characters.
MAX_MESSAGE = 1000
#: A refusal starts with a field (``goal.type: ...``, ``--max-velocity: ...``) ...
FIELDS = {name for kind in (PlanPath.Request, SampleDeformations.Request, FoldGoal,
                            Deformation, ExecutePath.Goal, SetDeformation.Request)
          for name in kind.get_fields_and_field_types()} | {
    'fold', 'sector_angles', 'tree', 'triangles', 'diagonals', 'base_panel', 'pattern_file',
    'rng', 'crease_directions', 'out', 'edges', 'vertices', 'faces', 'frame', 'file'}
#: ... or a file (a path), or says why the request has no answer.
REASONS = ('no path', 'no valid path', 'unreachable', 'budget', 'stopped', 'shutting down',
           'executing', 'intersect', 'penetrat', 'assignment', 'super-singular', 'DStretch',
           'cannot', 'developable', 'argument', 'invalid choice', 'required', 'unrecognized')


def refusal(message: str) -> Optional[str]:
    """Why a refusal message is wrong, or None when it is a proper refusal."""
    text = message.strip()
    if not text:
        return 'empty message'
    if 'internal error' in text.lower() or 'Traceback' in text:
        return 'internal error'
    if '\n' in text:
        return 'message of several lines'
    if len(text) > MAX_MESSAGE:
        return f'message of {len(text)} characters'
    text = text.removeprefix('error: ')
    head = re.match(r'[\w.\-]*', text.lstrip('-')).group(0)
    head = head.replace('-', '_')
    if any(head == f or head.startswith((f + '.', f + '_')) for f in FIELDS) \
            or text.startswith('/') or any(r in text for r in REASONS):
        return None
    return 'message names no field and no reason'
