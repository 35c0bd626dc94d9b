# Deep-3DMTS against the 3DMTS baseline (paper section 4, Table 3).
series: series1
start_offset: [0.0, 0.0]   # m, evaluation starts only; Series 2 uses [-0.05, 0.05]
examples: [0, 1, 2, 3]   # trials reported as Ex 1-4 and drawn in Fig. 4
videos: ${.examples}     # trials drawn as side-by-side GIFs in videos/ ([] = none)
checkpoint: null         # a trained .ckpt for each learned method without one of its own; null = its recipe
methods: [3dmts, deep_3dmts]   # method files (conf/method/), run on the same scenes and starts in this order
reference: 3dmts         # the method the paired Δ columns (Table 3) are taken against
device: auto             # the CNN's device: auto (GPU if present), cpu, cuda
workers: 0               # trial worker processes: 0 = one per CPU core (1 on a GPU); same results for any number
scene: null              # a scene node the trials are drawn from (e.g. defaults: /scene@evaluation.scene); null = the run's
segmentation: null       # a segmentation node for the trials; null = the run's (the training data keeps the run's)
