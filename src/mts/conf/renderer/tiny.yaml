# pybullet's TinyRenderer: CPU, headless, deterministic. Shadows stay off: they would darken
# the fruit behind the leaf, which the colour segmentation is not asked to handle.
backend: mts.sim.renderers.TinyRenderer
light_direction: [-1.0, 0.4, 1.0]
ambient: 0.6
diffuse: 0.35
specular: 0.05
