"""Every tolerance of fold_planner, named, with its unit and the reason for its value."""

#: rad.  Feasibility and singularity of shape parameters, and sign 0 of a triangle: a point
#: within this of a face of DStretch is on it.  Far above rounding (1e-15 rad) and far below
#: anything a folding cell can resolve.
TOLERANCE = 1e-9

#: rad per sector angle.  User input arrives rounded to about 6 decimals: sector angles
#: summing to ``2 pi`` within ``n * ROUNDING`` are developable, and the fold snaps them to
#: sum to exactly ``2 pi``.  The same for the alternating sum of Kawasaki's theorem.
ROUNDING = 1e-6

#: rad.  A diagonal this far from 0 and pi is regular: its placement loses at most about
#: ``1e-16 / REGULAR = 1e-10`` rad.  Closer, a construction tree is not used as a chart.
REGULAR = 1e-6

#: rad.  Fold angles within this of 0 or +-pi are taken as exactly flat or fully folded in
#: targets (FOLD files give degrees with a few decimals).
ANGLE_ROUNDING = 1e-6
