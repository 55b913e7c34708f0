# Archimedean spiral r = 3 mm * theta / (4 pi), two turns anticlockwise from the start POM (its centre) out to radius 3 mm; keypoints about 1.2 mm apart along the curve.
# Keypoints are at most 3 mm apart (the first one included, measured from the start).
name: spiral
units: mm
frame: relative   # offsets from the POM where the trace starts (x_0 = z_0)
keypoints:
  - [-0.584, 0.274]
  - [-0.592, -0.766]
  - [0.427, -1.133]
  - [1.322, -0.500]
  - [1.475, 0.600]
  - [0.858, 1.528]
  - [-0.198, 1.890]
  - [-1.275, 1.588]
  - [-2.032, 0.750]
  - [-2.260, -0.340]
  - [-1.935, -1.421]
  - [-1.156, -2.229]
  - [-0.101, -2.614]
  - [1.031, -2.515]
  - [2.015, -1.966]
  - [2.705, -1.072]
  - [3.000, -0.000]
