"""mts: 3D Move To See (3DMTS) and Deep-3DMTS visual servoing around occluding leaves."""

__version__ = "0.1.0"
