# One straight piece of a fold path in shape-parameter space.

# 'manhattan' (one diagonal moves) or 'linear' (several move together).
string type

# Tree diagonals that change, and creases whose fold angles change.
uint32[] moving_diagonals
uint32[] moving_creases

# Orientation signs (+1 / -1) of the tree triangles along the segment; they change only at
# waypoints where the flipped triangles are singular.
int8[] signs
