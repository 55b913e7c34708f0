# Object 2 of the paper: the YCB mustard bottle (#006).
name: mustard_bottle
description: >
  The YCB mustard bottle, held upright and grasped across its body. The body's horizontal
  cross-section is a flattened oval, 60 mm across the fingers here; it is modelled as a rounded
  rectangle 60 mm x 42 mm with 14 mm corner radius (the real body is deeper, about 95 mm; only
  the part near the fingers matters for contact, and a deeper prism would touch the palm). The tag sits
  on the cap, 6 mm off the body's centre toward the fingertips. Plastic: friction 0.95.
shape:
  type: rounded_rectangle
  width_mm: 60
  depth_mm: 42
  corner_radius_mm: 14
mass_kg: 0.15
friction: 0.95
tag:
  offset_mm: [0.0, 6.0]
  height_mm: 95
# The reachable POM region around the start grasp, mm from the start: the ray ends of
# `selfid plant check` (benchmarks/reach.py), x -25.6 .. +22.7, y -48.9 .. +6.9 mm. A trace may use
# sim.grasp.reach_fraction (70 %) of it: trajectories that leave that are refused (--force: try anyway).
reach_mm: [[-19.2, -5], [-20.6, -15.2], [-25.6, -35.5], [-22.9, -42.6], [-19.3, -46.6], [-5.9, -42.5], [-5.2, -42.1], [-1.1, -48.9], [3.5, -39.9], [11.2, -42.4], [17.6, -43.4], [22, -41], [22.7, -34.5], [19.2, -14.5], [17.8, -4.8], [16.3, 0.6], [15, 4.1], [9.2, 5.8], [4.2, 6.5], [-0.9, 6.9], [-6.2, 6.8], [-11.9, 5.8], [-18.2, 4.3], [-18.8, 0.9]]
