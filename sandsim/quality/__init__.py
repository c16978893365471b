"""Quality studies of the solver, outside the default study."""
