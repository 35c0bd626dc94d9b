# Table 1 with more in it (the out-of-distribution variants, conf/ood/): a seed gives its Table 1
# scene, then the extra leaves, neighbouring fruit like the target, and a light of its own.
defaults:
  - table1
  - _self_
_target_: mts.sim.table1.Table1Plus
extra_leaves: []          # leaf nodes like scene.leaf, each drawn with its own ranges
neighbours:
  count: [0, 0]
  distance: [0.1, 0.14]   # m, centre to centre across the view (>= the fruit's width)
  depth: [-0.02, 0.04]    # m, along the viewing axis (+: behind the target)
light: null               # {direction, diffuse, ambient}; null = the renderer's
