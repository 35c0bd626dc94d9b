# HSV thresholding of the red fruit (OpenCV hue 0-180), reference doc "Segmentation".
low_hue: [0, 10]
high_hue: [170, 180]
min_saturation: 100
min_value: 40
kernel: 5          # px, erode then dilate
min_area_px: 20    # smaller chosen region = no fruit
target:            # which red region is the target: the paper's rule, the largest (one fruit in view)
  _target_: mts.vision.targets.LargestBlob
