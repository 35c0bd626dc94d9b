# @package _global_
# OOD variant: Table 1, starts offset uniformly by up to ±10 cm on each coordinate.
evaluation:
  start_offset: [-0.1, 0.1]
