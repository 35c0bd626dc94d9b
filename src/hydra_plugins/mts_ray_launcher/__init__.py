"""`hydra/launcher=ray` (mts.cli.ray_launcher); Hydra takes launchers from this namespace only."""
