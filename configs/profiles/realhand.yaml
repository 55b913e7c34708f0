# Calibrated by `selfid calibrate --reference /work/shared/reference/realhand --config configs/profiles/realhand_start.yaml --steps 400 --evals 40 --seed 0`
# against the reference data in /work/shared/reference/realhand (median of objects): 44 simulated recordings.
# Fitted (each within its plausible range; docs/sim.md, "Calibration"):
#   step_units = 0.5717  (range 0.2-2: the typical step's size in action units: a unit choice, not an effect)
#   white_mm = 0.03232  (range 0-0.1: tracking noise at rest 0.02-0.04 mm (the reference data); a webcam tag tracker 0.01-0.1 mm)
#   slip_per_step = 0.002786  (range 0-0.02: slips on 0.05-0.5 % of steps (the reference data's jumps over 1 mm); up to 2 % allowed)
#   latency_ms = 46.23  (range 0-110: bus round trip of a sync write and read at 57600 baud (10-30 ms) plus up to one loop period)
#   servo_tau_ms = 154.6  (range 10-300: a Dynamixel position loop's response under tendon load: tens to a few hundred ms)
#   tension_fraction = 0.0672  (range 0-0.1: capstan e^(mu theta) - 1 with mu 0.05-0.15 (Dyneema on steel) over 1-2 rad of wrap, lumped)
# Statistics, simulated (fixed 10 Hz stepping) / target, and the residual (sim - real) / (real / 2):
#   noise_mm               0.03765 /   0.03769   -0.00
#   response_mm             0.1638 /    0.1758   -0.14
#   gain_cv                 0.2025 /    0.1787   +0.27
#   continuation             0.502 /    0.5896   -0.30
#   steps_to_reverse             5 /         5   +0.00
#   motion_lost               3.57 /     3.658   -0.05
#   return_ratio            0.2728 /    0.3858   -0.59
#   slip_pct               0.08333 /    0.1746   -1.05
#   jump_pct               0.08333 /    0.1342   -0.76
#   predict_k30            -0.3859 /    0.7179   -3.08
#   grasp_loss_per_100           0 /    0.1572   -2.00
sim:
  profile: hardware
  effects:
    servo:
      backlash_units: 0.0
      deadband_units: 0.1
    friction:
      tendon_N: 0.0
      joint_Nm: 0.001
    sensing:
      enabled: true
      white_mm: 0.032318041656103545
    tension_friction:
      enabled: true
      tension_fraction: 0.06720495934785098
    stick_slip:
      enabled: true
      slip_per_step: 0.0027856958361029732
    creep:
      enabled: true
  stepping:
    latency_ms: 46.23239329703931
    servo_tau_ms: 154.58568654978274
