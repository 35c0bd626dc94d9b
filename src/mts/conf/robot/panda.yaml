# A Franka Panda carrying the camera array (mts.sim.panda): pybullet's own URDF, the array on a
# fixed camera link 11 cm ahead of the hand, beyond the fingertips. The base is placed so that
# the home joints put the camera at the Table 1 start looking along +x, and the whole Series 2
# start box lies within reach (checked before any trial).
_target_: mts.sim.panda.Panda
urdf: franka_panda/panda.urdf
hand_link: panda_hand
base_position: [-0.061, 0.59, -0.229]     # m, world
home_joints: [0.0, -1.4, 0.0, -2.1, 0.0, 2.3, 0.785]  # rad, the wrist (q6) mid-range: room to look up and down
camera_offset: [0.0, 0.0, 0.11]           # m, in the hand's frame (its z: the optical axis)
ik_tolerance_mm: 1.0                       # a reached pose farther off stops the episode: unreachable
ik_tolerance_deg: 1.0
ik_iterations: 100
ik_damping: 0.05
ik_home_gain: 0.1                          # null-space pull toward home per solver step: no drift into a limit
