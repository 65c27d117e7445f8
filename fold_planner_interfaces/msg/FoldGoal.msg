# Where a fold path should end.

string TYPE_DEFORMATION=deformation
string TYPE_FLAT=flat
string TYPE_FOLD_ANGLES=fold_angles
string TYPE_TARGET=target

# 'deformation': end at `deformation` (its diagonals, rad, and signs; other fields ignored).
# 'flat': the unfolded state of a developable fold (every triangle singular).
# 'fold_angles': the nearest deformation whose crease creases[k] has fold angle
#   fold_angles[k] (rad, wrapped to (-pi, pi]); the others are free.
# 'target': the fold angles of the node's pattern_file (its edges_foldAngle, in frame 0 or
#   its first foldedForm frame; creases without one are free); only for the node's own
#   fold (an empty FoldSpec), and only while the parameter pattern_file is set. Other
#   fields ignored.
string type
Deformation deformation
uint32[] creases
float64[] fold_angles
