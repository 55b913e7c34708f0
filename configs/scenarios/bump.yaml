# A knock in the middle of a trace, on the hardware profile: after the run's 35th action (with 20
# initial exploratory actions, the 15th MPC step: mid-trace on every shipped trajectory) the object is knocked 1.5 mm along the
# finger pads (toward the tips) and turned by 5 degrees in one step, and the hand settles. (A
# knock across the fingers is mostly undone by the fingers' springs: 0.2-0.8 mm remain; along the
# pads friction holds the object where the knock left it: 1.5-1.7 mm remain, measured.)
# Use it as a run configuration: selfid trace square --session S --create --config configs/scenarios/bump.yaml
sim:
  profile: hardware
  events:
    - at_step: 35
      bump: {dx_mm: 0.0, dy_mm: 1.5, dtheta_deg: 5.0}
