# What +experiment=bench measures, and how much of it.
trials: 3                 # eligible scenes timed per method
render_repeats: 300       # bare renders timed for the render limit (views of one trajectory)
datagen_trajectories: null  # trajectories per timed data-generation run; null = the run's own dataset (55 for the main job)
train_batches: 8          # training batches timed in the Lightning and the bare loop
recipes: [paper, fast]    # conf/recipe/: each runs table3_series2 from an empty cache and has its servo rate timed
methods: [3dmts, deep_3dmts, deep_3dmts_full, hybrid]   # conf/method/: servo steps timed side by side
scenes: [greenhouse]     # conf/scene/: render and servo rates measured beside the run's scene
robots: [panda]          # conf/robot/: servo rates with the arm carrying the cameras, beside the floating camera's
executors: [ray]         # conf/executor/: data generation at 2 workers timed between two local-pool runs (needs the extra)
