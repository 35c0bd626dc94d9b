# soak.episodes fresh scenes in one process, with its memory, descriptors, clients and step times.
_target_: mts.experiments.soak.SoakRunner
