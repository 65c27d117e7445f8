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

#: A target counts as reached within this, rad (or the file's own inconsistency).
REACHED = 1e-6

#: Relative to the pattern size (diagonal of its bounding box): frame 0's vertices lie
#: within this of one plane.  Exports are rounded to about 6 significant digits.
PLANARITY_TOLERANCE = 1e-6

#: Relative to the pattern size: two vertices closer than this are duplicates.
DUPLICATE_TOLERANCE = 1e-9

#: Degrees: a fold angle within this of 0 counts as 0 for the assignment sign rules, and
#: within this beyond +-180 is taken as +-180 (FOLD writers round).
ANGLE_TOLERANCE_DEG = 1e-6

#: rad.  Sector angles whose sum is within this of ``2 pi`` are taken as developable
#: (exports carry a few 1e-6 of coordinate noise) and rescaled to sum to exactly ``2 pi``.
CLOSURE_LIMIT = 1e-4

#: rad.  A sector within this of pi (or above) is refused: its creases would not fix the
#: panel's plane.
SECTOR_MARGIN = 1e-9

#: Largest deviation of ``R^T R`` from the identity accepted in a panel frame.
ROTATION_TOLERANCE = 1e-6

#: Largest fold-angle error of a solved fold-angle goal, rad (checked by forward kinematics).
IK_TOLERANCE = 1e-9

#: Largest fold-angle difference between the extrapolated limit and the exact end, rad:
#: beyond it the chart's limit is another state.  Fold angles next to a singular end go
#: like ``a + b sqrt(d)``; extrapolating from ``d`` and ``4 d`` leaves an error of order
#: ``d = 1e-8``.
LIMIT_TOLERANCE = 1e-6

#: rad.  A spherical triangle whose half slack (half perimeter minus a side, or pi minus the
#: half perimeter) is below this is exactly singular: its angles are snapped to 0 or pi.
SNAP = 1e-12

#: Share of a squared diagonal's range ``[(r_i - r_k)^2, (r_i + r_k)^2]`` (Approach One)
#: within which it is at an end: creases coincide or oppose (``beta`` within about 2e-6 rad
#: of 0 or pi, the order of ``REGULAR``).
RANGE_END = 1e-12

#: Shape parameters closer than this are equal, rad.
SAME = 1e-12

#: Dimensionless (a sine).  A vector whose component perpendicular to an axis is at most this
#: fraction of its length lies on the axis: the direction of that component is rounding
#: (1e-16) amplified past any use, so a fixed perpendicular is taken instead.
COLLINEAR = 1e-12
