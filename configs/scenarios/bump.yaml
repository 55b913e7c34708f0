# A knock in the middle of a trace, on the hardware profile: after the run's 50th action (with 20
# initial exploratory actions, about the 30th MPC step) the object is displaced by 1.5 mm across
# the fingers and turned by 5 degrees in one step, as a knock would, and the hand settles.
# Use it as a run configuration: selfid trace square --session S --create --config configs/scenarios/bump.yaml
sim:
  profile: hardware
  events:
    - at_step: 50
      bump: {dx_mm: 1.5, dy_mm: 0.0, dtheta_deg: 5.0}
