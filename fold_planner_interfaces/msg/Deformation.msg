# One deformation of a single-vertex fold (rigid motions factored out).

# Shape parameters: central angle of every tree diagonal, rad, in the tree's diagonal order.
float64[] diagonals

# Orientation sign of every tree triangle: sign(det[P[i], P[j], P[k]]), 0 when singular.
int8[] signs

# Fold angle of every crease, rad in [-pi, pi]; 0 unfolded, > 0 valley seen from the side the
# panel normals P[i] x P[i+1] point to; +pi and -pi are fully folded as a valley and as a
# mountain (the panels are stacked either way: the side they folded from tells them apart).
float64[] fold_angles

# Unit direction of every crease from the apex (unitless), in the base panel's frame.
geometry_msgs/Vector3[] crease_directions

# Indices of the singular triangles (vertices on one great circle).
uint32[] singular_triangles
