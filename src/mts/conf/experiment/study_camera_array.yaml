# @package _global_
# Study: what the paper's 9-camera array costs and buys. 3DMTS alone on 24 eligible scenes for
# each array layout (grid9 = the paper, plus5, row3, column3) and radius (0.04, 0.07, 0.10 m):
# success (final occlusion <= 5 %), steps, final size, final-position spread and step time,
# gathered into sweep.csv/.md and sweep.png/.pdf in the sweep folder.
defaults:
  - override /hydra/sweeper: basic
  - override /runner: baseline

progress: false
trials:
  n_trials: 24
  seed: 0

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      camera.layout: grid9,plus5,row3,column3
      camera.radius: 0.04,0.07,0.10
  callbacks:
    sweep:
      metrics: [3dmts.success, 3dmts.steps, 3dmts.final_size_pct, 3dmts.final_spread_mm, 3dmts.step_ms_median]
      x: camera.layout
      title: "Study: the 3DMTS camera array (24 scenes per job)"
