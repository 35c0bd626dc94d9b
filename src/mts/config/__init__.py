"""The config schemas and where the YAML lives (no torch, no pybullet)."""
