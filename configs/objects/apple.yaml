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
