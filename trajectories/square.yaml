# Square, side 6 mm, centred on the start POM. From the start down to the middle of the bottom side, then anticlockwise round the square back to it.
# Keypoints are at most 3 mm apart (the first one included, measured from the start).
name: square
units: mm
frame: relative   # offsets from the POM where the trace starts (x_0 = z_0)
keypoints:
  - [0.000, -3.000]
  - [3.000, -3.000]
  - [3.000, 0.000]
  - [3.000, 3.000]
  - [0.000, 3.000]
  - [-3.000, 3.000]
  - [-3.000, 0.000]
  - [-3.000, -3.000]
  - [0.000, -3.000]
