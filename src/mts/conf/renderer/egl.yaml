# pybullet's EGL plugin: fast on a GPU; on a CPU it falls back to Mesa's software renderer.
defaults:
  - tiny
  - _self_
backend: mts.sim.renderers.EglRenderer
