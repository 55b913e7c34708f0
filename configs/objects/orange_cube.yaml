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
# The reachable POM region around the start grasp, mm from the start: the ray ends of
# `selfid plant check` (benchmarks/reach.py), x -29.2 .. +27.9, y -47.1 .. +9.9 mm. A trace may use
# sim.grasp.reach_fraction (70 %) of it: trajectories that leave that are refused (--force: try anyway).
reach_mm: [[-27.7, -5.3], [-29.2, -17.5], [-24.6, -28.5], [-24.2, -29.8], [-17.7, -34.1], [-13, -39.5], [-4.3, -40.7], [-1.6, -47.1], [5.5, -40.7], [16.8, -36.9], [21.5, -31.7], [25.9, -28.8], [24.1, -26], [27.9, -18.8], [24.3, -7], [21.2, 0.7], [14.6, 5.9], [9.4, 8.3], [4.4, 9.5], [-0.3, 9.9], [-5.2, 9.9], [-10, 8.9], [-17.1, 6.8], [-24.8, 2]]
