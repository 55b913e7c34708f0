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
