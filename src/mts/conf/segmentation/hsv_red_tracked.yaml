# The paper's HSV thresholds, with the target tracked among other fruit (scene=greenhouse):
# at the start the red region nearest the image centre, then the one nearest where the target was.
defaults:
  - hsv_red
  - _self_
target:
  _target_: mts.vision.targets.TrackedBlob
  max_jump_px: 40    # farther than this from where it was, the target is lost (256 px image)
