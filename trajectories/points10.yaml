# Ten points to put the object on and hold it there (selfid trace points10: waypoints mode), spread
# over the box the shipped paths use (within 4 x 3.4 mm of the start, inside every object's reach,
# docs/sim.md), consecutive points 1.4-4.2 mm apart, the last one back at the start.
# The same points traced as a path: selfid trace points10 --mode path.
name: points10
units: mm
frame: relative   # offsets from the POM where the trace starts
mode: waypoints
keypoints:
  - [3.0, 0.0]
  - [3.0, 3.0]
  - [0.0, 3.0]
  - [-3.0, 2.0]
  - [-4.0, -1.0]
  - [-2.0, -3.4]
  - [1.5, -3.0]
  - [4.0, -2.0]
  - [1.0, 1.0]
  - [0.0, 0.0]
