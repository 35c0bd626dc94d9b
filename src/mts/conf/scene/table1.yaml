# The simulated scene of paper Table 1. Fruit and leaf sizes are not given in the paper; they
# are calibrated so that start and final fruit sizes land in Table 3's ranges (see README).
_target_: mts.sim.table1.Table1Scene   # the class that builds the scene (mts.sim.scene, "the scene protocol")
fruit:
  position: [0.4, 0.6, 0.7]       # m, Table 1
  width: 0.08                     # m, across the shoulders (a sweet pepper of about 8 cm)
  height: 0.085                   # m
  lobes: 4
  lobe_depth: 0.07                # relative radial depth of the lobes
  color: [0.78, 0.06, 0.05]
  stem_color: [0.2, 0.45, 0.12]
  stalk: true                     # a plant stalk behind the fruit
leaf:
  reference_position: [0.3, 0.55, 0.7]   # m, Table 1 occlusion reference position
  length: 0.14                    # m, blade length
  width: 0.075                    # m, blade width
  cup: 0.006                      # m, rise of the blade edges above the midrib
  vertical_offset: [-0.06, 0.06]  # m, Table 1
  horizontal_offset: [-0.08, 0.08]  # m, Table 1 (world y)
  angle_offset: [-1.5707963267948966, 1.5707963267948966]  # rad, about the viewing axis, Table 1
  color: [0.18, 0.5, 0.12]
start_position: [0.04, 0.59, 0.68]  # m, Table 1 initial end-effector position
start_offset: [0.0, 0.0]            # m, uniform offset per start coordinate (Series 2: [-0.05, 0.05])
