"""The `beyond-grid` command line: the top of the dependency order
(dsl <- beyond_grid <- synth <- beyond_grid_cli)."""
