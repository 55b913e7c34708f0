# Object 5 of the paper: the YCB toy airplane (#072-a).
name: toy_airplane
description: >
  The YCB toy airplane's fuselage block (#072-a) grasped near its nose. Its irregular section is
  approximated by a convex heptagon about 44 mm across and 40 mm deep, not symmetric about
  either axis, so the contact normals and the lever arm of the tag change as it turns. The tag
  is 4 mm off centre. Painted plastic: friction 1.0.
shape:
  type: polygon
  vertices_mm: [[-22, -14], [-8, -20], [16, -17], [22, -4], [18, 14], [2, 20], [-17, 12]]
mass_kg: 0.05
friction: 1.0
tag:
  offset_mm: [4.0, 2.0]
  height_mm: 30
