# One straight piece of a fold path in shape-parameter space.

# 'manhattan' (one diagonal moves) or 'linear' (several move together).
string type

# The construction tree (chart) the segment is straight in: the fold's own, or another
# triangulation of the same vertex where the fold's is super-singular ('fan:K' or
# 'i,j,k;...'). moving_diagonals and signs refer to its diagonals and triangles.
string tree

# Tree diagonals that change, and creases whose fold angles change.
uint32[] moving_diagonals
uint32[] moving_creases

# Orientation signs (+1 / -1) of the tree triangles along the segment; they change only at
# waypoints where the flipped triangles are singular.
int8[] signs
