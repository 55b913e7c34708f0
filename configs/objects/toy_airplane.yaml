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
# The reachable POM region around the start grasp, mm from the start: the ray ends of
# `selfid plant check` (benchmarks/reach.py), x -32.5 .. +21.2, y -51.1 .. +10.7 mm. A trace may use
# sim.grasp.reach_fraction (70 %) of it: trajectories that leave that are refused (--force: try anyway).
reach_mm: [[-26.1, -4], [-31.6, -14.1], [-32.5, -25], [-28.3, -35.1], [-25.2, -38.9], [-26.7, -41.9], [-23.7, -51.1], [-1.9, -48.3], [-0.6, -49.1], [12.5, -41.9], [10.7, -32.8], [14.2, -36.1], [17, -33.7], [15.7, -23.6], [20.1, -15.3], [21.2, -6.5], [17.8, 2.7], [13.4, 7.2], [8.7, 9.6], [4.3, 10.7], [0.1, 10.6], [-4.2, 9.5], [-9.8, 7.5], [-16.7, 3.5]]
