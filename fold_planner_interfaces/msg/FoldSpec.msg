# A single-vertex fold. Leave sector_angles empty to mean "the node's configured fold"
# (its parameters pattern_file, else sector_angles, and construction_tree; a pattern file's
# fold keeps the file's assignment); tree and triangles are ignored then. A fold given by
# sector_angles has every crease free (assignment U).

# Panel angles at the apex, rad, each in (0, pi); panel i lies between creases i and i+1.
float64[] sector_angles

# Construction tree: 'fan:K' or triangles 'i,j,k;i,j,k;...'. Empty means 'fan:0'.
string tree

# Alternative to tree: the n-2 triangles (i, j, k) flattened, 3 (n - 2) crease indices.
# When not empty it takes precedence over tree.
uint32[] triangles
