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
# The reachable POM region around the start grasp, mm from the start: the ray ends of
# `selfid plant check` (benchmarks/reach.py), x -22.9 .. +21.0, y -49.4 .. +10.0 mm. A trace may use
# sim.grasp.reach_fraction (70 %) of it: trajectories that leave that are refused (--force: try anyway).
reach_mm: [[-22.9, -5.2], [-22.8, -14], [-20.4, -23.5], [-22.1, -33.8], [-18.1, -31.7], [-17.2, -38.7], [-4.1, -46.3], [-0.3, -49.4], [15.9, -39.3], [14, -30.9], [15.9, -33.9], [21, -35.6], [16.3, -22.4], [18.9, -13.4], [19, -5.1], [16.3, 1.5], [12, 5.7], [7.4, 8.2], [3.1, 9.6], [-1.2, 10], [-5.5, 9.8], [-10.2, 8.8], [-15.3, 6.4], [-20, 1.7]]
