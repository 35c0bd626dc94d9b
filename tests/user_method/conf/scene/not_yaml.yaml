# Not YAML on purpose: a bracket left open (tests/test_bad_input.py).
_target_: mts.sim.table1.Table1Scene
start_position: [0.04, 0.59
start_offset: [0.0, 0.0]
