n_trials: 12
seed: 0              # first candidate scene seed
# A start is eligible when the leaf hides part, not all, of the fruit (simulator masks):
min_occlusion: 0.02  # less hidden than this = not occluded
max_occlusion: 0.85  # more hidden than this (or nothing segmentable) = fully hidden
max_candidates: 2000
