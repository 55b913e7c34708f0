# Equilateral triangle, side 8 mm, base horizontal, bounding box centred on the start POM. The trace runs from the start down to the middle of the base, then anticlockwise round the triangle back to it.
# Keypoints are at most 3 mm apart (the first one included, measured from the start).
name: triangle
units: mm
frame: relative   # offsets from the POM where the trace starts (x_0 = z_0)
keypoints:
  - [0.000, -1.732]
  - [0.000, -3.464]
  - [2.000, -3.464]
  - [4.000, -3.464]
  - [2.667, -1.155]
  - [1.333, 1.155]
  - [0.000, 3.464]
  - [-1.333, 1.155]
  - [-2.667, -1.155]
  - [-4.000, -3.464]
  - [-2.000, -3.464]
  - [0.000, -3.464]
