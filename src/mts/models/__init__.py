"""The Deep-3DMTS CNN (torch and Lightning; never pybullet)."""
