# Object 4 of the paper: an orange foam cube (the source object of the transfer experiment).
name: orange_cube
description: >
  A 40 mm foam cube grasped on two opposite faces: a square cross-section 40 mm x 40 mm with
  3 mm rounded edges. Its flat faces make the contact switch between face and edge as it turns.
  The tag is in the middle of the top face. Foam: friction 1.2.
shape:
  type: rounded_rectangle
  width_mm: 40
  depth_mm: 40
  corner_radius_mm: 3
mass_kg: 0.03
friction: 1.2
tag:
  offset_mm: [0.0, 0.0]
  height_mm: 20
