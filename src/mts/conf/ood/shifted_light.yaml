# @package _global_
# OOD variant: Table 1 lit from the other side and above, brighter and with less ambient light
# (the renderer's: direction [-1, 0.4, 1], diffuse 0.35, ambient 0.6).
defaults:
  - /scene@evaluation.scene: table1_plus
evaluation:
  scene:
    light:
      direction: [-0.3, -1.0, 0.6]
      diffuse: 0.6
      ambient: 0.4
