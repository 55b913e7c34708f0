# The simulated Yale OpenHand Model O (planar). Units in each field's name; see docs/sim.md.
# Finger A stands for the Model O's two parallel fingers (one control, doubled springs,
# stiffness and force limit); finger B is the thumb opposite. Geometry tuned for a reachable
# POM box of at least 10 x 9 mm around the start grasp on every shipped object (docs/sim.md).
hand:
  base_spacing_mm: 115        # proximal joint of finger A to the thumb's
  palm_y_mm: 10               # palm surface above the line of proximal joints
  grasp_y_mm: 82              # where objects are handed in (their reference point)
  coupled_fingers: 2
  finger:
    proximal_length_mm: 55
    distal_length_mm: 37.5
    link_radius_mm: 9
    pulley_proximal_mm: 11    # tendon moment arms: equal, so both joints flex together
    pulley_distal_mm: 11
    spring_proximal_Nm_per_rad: 0.25
    spring_distal_Nm_per_rad: 0.135
    spring_rest_rad: -0.06    # springs preloaded slightly open
    joint_max_rad: 1.9
    joint_damping_Nms_per_rad: 0.005   # about critical for the springs and link inertia: fast settling
actuator:
  spool_radius_mm: 10         # one action unit (1 degree of spool) = 0.1745 mm of tendon
  ticks_per_rev: 4096         # Dynamixel XM430 resolution: targets move in 0.088-unit ticks
  stiffness_N_per_mm: 10      # servo position loop + tendon + finger-pad compliance, per finger
  force_limit_N: 115          # 0.4 x stall of an XM430-W210 (3.0 N m) on a 10 mm spool ~ 120 N
  target_max_units: 200       # 35 mm of tendon
grasp:
  close_step_units: 0.5
  preload_units: 30           # 5.2 mm of tendon squeeze after contact
  min_contact_force_N: 0.05
physics:
  timestep_s: 0.001
  settle_velocity: 1.0e-4
  settle_chunk: 10
  max_settle_steps: 2000
  noslip_iterations: 10
noise:
  pom_std_mm: 0.1
