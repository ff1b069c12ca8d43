"""beyond-grid's engine: game specs, levels, the pybullet world, the game
runtime, rendering and the command line."""
