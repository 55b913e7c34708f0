# The starting point of `selfid calibrate` for configs/profiles/realhand.yaml (docs/sim.md,
# "Calibration"): the hardware profile, with what the physics says before any fit --
#  * no gear backlash: the XM430 reads its output shaft, and a preloaded tendon keeps the gears
#    on one flank (the tendon never unloads them);
#  * a position loop's deadband of about one encoder tick (0.088 deg) either side;
#  * tendon friction that grows with tension (effect 9, fitted) instead of a fixed 1 N, and light
#    joint friction (steel pins in plastic bushings);
#  * tendon creep under load at its physical rate (effect 11; the reference data holds no
#    control still, so it cannot pin it).
sim:
  profile: hardware
  effects:
    servo: {backlash_units: 0.0, deadband_units: 0.1}
    friction: {tendon_N: 0.0, joint_Nm: 0.001}
    creep: {enabled: true}
