# Object 1 of the paper: a pill bottle.
name: pill_bottle
description: >
  A plastic pill bottle held upright, grasped around its body. Its horizontal cross-section is a
  circle, 36 mm across; the AprilTag is on the centre of the cap. Smooth plastic against the
  rubber finger pads: friction 0.9.
shape:
  type: circle
  diameter_mm: 36
mass_kg: 0.06
friction: 0.9
tag:
  offset_mm: [0.0, 0.0]
  height_mm: 45
