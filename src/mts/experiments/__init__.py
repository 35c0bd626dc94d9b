"""Hydra entry points, orchestration and caching: `python -m mts.experiments +experiment=NAME`."""
