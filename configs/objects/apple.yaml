# Object 3 of the paper: the YCB apple (#013).
name: apple
description: >
  The YCB apple (about 75 mm across) pinched above its equator, where the fingers touch it: the
  cross-section there is a slightly oval disc, modelled as an ellipse 58 mm across the fingers
  and 54 mm deep. The tag is stuck beside the stem, 3 mm off centre. Waxy skin: friction 1.0.
shape:
  type: ellipse
  width_mm: 58
  depth_mm: 54
mass_kg: 0.15
friction: 1.0
tag:
  offset_mm: [3.0, -2.0]
  height_mm: 35
# The reachable POM region around the start grasp, mm from the start: the ray ends of
# `selfid plant check` (benchmarks/reach.py), x -31.0 .. +24.4, y -43.6 .. +7.6 mm. A trace may use
# sim.grasp.reach_fraction (70 %) of it: trajectories that leave that are refused (--force: try anyway).
reach_mm: [[-25.7, -0.4], [-27.3, -5.8], [-29.6, -15], [-31, -27.9], [-30.1, -33.8], [-29, -38.9], [-21.8, -42.2], [-9.6, -43.2], [-4.3, -43.6], [6.7, -36.6], [20.1, -35.2], [21.9, -32.2], [21.5, -28], [23, -22.6], [24.4, -10.3], [23.2, -2.3], [21.4, 2.3], [18.6, 5.5], [10.7, 6.9], [4.8, 7.5], [-1.2, 7.6], [-7.2, 7.1], [-13.5, 5.9], [-21.8, 3.6]]
