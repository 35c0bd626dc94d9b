# The 3x3 camera array of 3DMTS (reference doc "Camera array"); the centre camera is the reference.
layout: grid9          # one of layouts: the paper's 3x3; plus5, row3 or column3 for the array study
layouts:               # the cameras each uses, indices into the 3x3 grid (row-major, 4 = the reference)
  grid9: [0, 1, 2, 3, 4, 5, 6, 7, 8]
  plus5: [1, 3, 4, 5, 7]       # the reference and its four edge neighbours
  row3: [3, 4, 5]              # a horizontal line: no vertical derivative
  column3: [1, 4, 7]           # a vertical line: no horizontal derivative
radius: 0.07           # m, Table 1
angle_step_deg: 30.0   # angle between neighbouring cameras on the array sphere
image_size: 256        # px, square images
fov_deg: 60.0
near: 0.005            # m, clipping planes
far: 2.0
