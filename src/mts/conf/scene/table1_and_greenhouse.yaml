# The paper's Table 1 scene and the greenhouse plant, each as its own file has it: every scene seed
# draws one of them by weight (its own stream of the seed), then that scene's draw for the seed.
# The training scenes of dataset=randomized (docs/scenes.md, "Training on randomised scenes").
defaults:
  - table1@members.table1
  - greenhouse@members.greenhouse
  - _self_
_target_: mts.sim.mixture.SceneMixture
weights: {table1: 1.0, greenhouse: 1.0}
start_position: [0.04, 0.59, 0.68]  # m, the members' (Table 1's)
start_offset: [0.0, 0.0]            # m, passed to the chosen member's draw
