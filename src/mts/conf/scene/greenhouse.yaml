# A procedural sweet-pepper plant in a greenhouse, drawn per scene seed (mts.sim.greenhouse).
# Ranges are [low, high]; integers inclusive. The target sits where Table 1's fruit does, and the
# occluding leaf keeps Table 1's placement, so the two scenes share their camera geometry.
_target_: mts.sim.greenhouse.GreenhouseScene
target_position: [0.4, 0.6, 0.7]   # m
fruit:                              # kinds the target and each neighbour draw from
  - {width: [0.07, 0.09], height_ratio: [0.95, 1.2], lobes: [3, 4], lobe_depth: [0.03, 0.09],   # ripe
     color_low: [0.65, 0.03, 0.03], color_high: [0.85, 0.12, 0.08], stem_color: [0.2, 0.45, 0.12]}
  - {width: [0.06, 0.085], height_ratio: [0.9, 1.15], lobes: [3, 4], lobe_depth: [0.04, 0.1],   # dark red
     color_low: [0.5, 0.02, 0.03], color_high: [0.65, 0.07, 0.06], stem_color: [0.2, 0.42, 0.1]}
  - {width: [0.065, 0.085], height_ratio: [1.0, 1.25], lobes: [2, 4], lobe_depth: [0.02, 0.07],  # turning
     color_low: [0.8, 0.18, 0.04], color_high: [0.9, 0.28, 0.08], stem_color: [0.22, 0.45, 0.12]}
neighbours:
  count: [0, 3]
  distance: [0.1, 0.18]             # m, centre to centre across the view (>= the widest two fruit)
  depth: [-0.02, 0.08]              # m, along the viewing axis (+: behind the target)
stem:
  offset: 0.07                      # m, behind the target (Table 1's stalk)
  radius: 0.01
  bottom: 0.2                       # m, world z
  top: 1.2
  color: [0.2, 0.45, 0.12]
leaf_count: [6, 12]                 # leaves on the plant, the occluding one included
leaves:                             # kinds each leaf draws from
  - {length: [0.1, 0.18], width_ratio: [0.45, 0.6], cup: [0.0, 0.012], petiole: [0.03, 0.08],   # mature
     droop: [-0.2, 0.7], color_low: [0.1, 0.35, 0.06], color_high: [0.25, 0.58, 0.18]}
  - {length: [0.05, 0.1], width_ratio: [0.4, 0.55], cup: [0.0, 0.006], petiole: [0.02, 0.05],   # young
     droop: [-0.5, 0.3], color_low: [0.25, 0.55, 0.15], color_high: [0.4, 0.7, 0.25]}
occluder:                           # the leaf hanging in front of the target: Table 1's ranges
  reference_position: [0.3, 0.55, 0.7]
  vertical_offset: [-0.06, 0.06]
  horizontal_offset: [-0.08, 0.08]
  angle_offset: [-1.5707963267948966, 1.5707963267948966]
light:
  azimuth: [-1.0, 1.0]              # rad about world z; 0: from behind the camera
  elevation: [0.3, 1.1]             # rad above the horizontal
  diffuse: [0.2, 0.5]               # intensity (Table 1: 0.35)
  ambient: [0.5, 0.7]               # (Table 1: 0.6)
backdrop:
  distance: 1.5                     # m, the wall's world x (camera.far is 2 m)
  variants: 8                       # generated wall textures
start_position: [0.04, 0.59, 0.68]  # m, Table 1
start_offset: [0.0, 0.0]
