# The 3x3 camera array of 3DMTS (reference doc "Camera array"); the centre camera is the reference.
layout: grid9          # the paper's 3x3; plus5, row3 or column3 for the array study
radius: 0.07           # m, Table 1
angle_step_deg: 30.0   # angle between neighbouring cameras on the array sphere
image_size: 256        # px, square images
fov_deg: 60.0
near: 0.005            # m, clipping planes
far: 2.0
