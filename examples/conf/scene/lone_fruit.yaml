# A user's scene (examples/lone_fruit.py): on the search path with --config-dir.
_target_: lone_fruit.LoneFruit
position: [0.4, 0.6, 0.7]
width: [0.06, 0.09]
start_position: [0.04, 0.59, 0.68]
start_offset: [0.0, 0.0]
