"""The worlds stage: the foraging grid, its actions, the compiled step and observation, rendering."""
