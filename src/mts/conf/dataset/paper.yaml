# The training data of paper section 3.1: 55 eligible 3DMTS trajectories, 30 samples each,
# split 70:30 at random into 1155 train / 495 validation samples.
n_trajectories: 55
seed: 100000              # scene seeds 100000, 100001, ...; evaluation seeds stay below
samples_per_trajectory: 30
early_steps: [2, 15]      # 1-based; step 1 is the start image
n_early: 14
n_middle: 5
n_last: 10
val_fraction: 0.3
split_by: sample          # sample (paper) or trajectory (whole trajectories on one side)
workers: 0                # simulation processes, 0 = one per CPU core; any number gives the same bytes
beyond_best_view: []      # m past each trajectory's end along the optical axis: extra samples (docs/overshoot.md)
scene: null               # the scene the data is drawn in (a scene node, as dataset=randomized sets it); null = the run's
segmentation: null        # the data servo's segmentation; null = the run's
