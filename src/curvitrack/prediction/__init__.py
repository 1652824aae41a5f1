"""USV motion predictors (run on real vehicles: no dependency on curvitrack.sim)."""
