# The letter pi, 8 mm wide and 6 mm tall, bounding box centred on the start POM: left leg up, the bar from its left end to its right end (retracing 2 mm), back to the right leg and down it.
# Keypoints are at most 3 mm apart (the first one included, measured from the start).
name: pi
units: mm
frame: relative   # offsets from the POM where the trace starts (x_0 = z_0)
keypoints:
  - [-1.000, -1.500]
  - [-2.000, -3.000]
  - [-2.000, 0.000]
  - [-2.000, 3.000]
  - [-4.000, 3.000]
  - [-1.333, 3.000]
  - [1.333, 3.000]
  - [4.000, 3.000]
  - [2.000, 3.000]
  - [2.000, 0.000]
  - [2.000, -3.000]
