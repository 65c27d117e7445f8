"""Planning in DSpace: goals, strata crossings, Manhattan orders, timing, planner."""
