# What +experiment=soak measures: one process running both methods on fresh scenes, episode
# after episode, with its memory, file descriptors, pybullet clients and step times recorded.
episodes: 1000   # scenes, each run by 3DMTS and by Deep-3DMTS
warmup: 50       # episodes before the memory baseline (allocator and caches settle)
window: 100      # episodes in the early and the late step-time medians compared for drift
