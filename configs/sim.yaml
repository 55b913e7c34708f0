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
  margin_floor_N: 0.5         # a finger pressing less than this: stop holding the object (2.5-7 N in a trace)
  reach_fraction: 0.7         # trajectories must stay within 70 % of an object's measured reach_mm
physics:
  timestep_s: 0.001
  settle_velocity: 1.0e-4
  settle_chunk: 10
  max_settle_steps: 2000
  noslip_iterations: 10
noise:
  pom_std_mm: 0.1
# The profile: 'ideal' is the hand above with 0.1 mm Gaussian noise on the POM; 'hardware' adds
# the real Model O's difficulties below, each effect on its own switch (docs/sim.md, "The
# hardware profile", gives each magnitude's source and plausible range).
profile: ideal
effects:
  camera:                     # 1. the POM measured by a rendered camera and the real tag tracker
    enabled: true
    width: 1024               # the paper's camera: 1024 x 512
    height: 512
    fx: 760.0                 # px: a 68 degree horizontal field of view, an ordinary USB webcam
    distance_mm: 350.0        # camera to the tag plane
    tag_size_mm: 25.0
    noise_std: 3.0            # exposure noise, gray levels
    blur_px: 0.8              # optical blur, Gaussian sigma
    contrast: 0.8
    supersample: 2
    roi_px: 96
    frames_per_observation: 3
    max_retry_frames: 10
    quad_decimate: 2.0
    min_decision_margin: 20.0
  calibration:                # 2. no hand-eye calibration: the camera mounted a little off
    enabled: true
    tilt_deg: 3.0
    yaw_deg: 5.0
    distance_mm: 20.0
    offset_mm: 15.0
  servo:                      # 3. XM430 backlash (e-Manual: 15 arcmin) and position-loop deadband
    enabled: true
    backlash_units: 0.25
    deadband_units: 0.2
  friction:                   # 4. Coulomb friction along the tendons and in the joints
    enabled: true
    tendon_N: 1.0
    joint_Nm: 0.004
  regrasp:                    # 5. a new grasp each run
    enabled: true
    offset_mm: 3.0
    angle_deg: 10.0
    preload_units: 8.0
  step_end:                   # 7. a step ends as on the hand: when no servo reports Moving, then the camera's frames
    enabled: true
    moving_threshold_rpm: 2.29  # XM430 Moving Threshold, default 10 x 0.229 rev/min
    profile_velocity_rpm: 30.0  # the hardware backend's profile velocity
    frames_ms: 100.0            # 3 frames at 30 Hz after the servos stop
  # 8-11: the real hand's remaining behaviour (docs/sim.md, "The real hand's remaining behaviour"):
  # off in the hardware profile (its results stay as measured), on in configs/profiles/realhand.yaml
  sensing:                    # 8. a real camera's sensing noise on top of the tracker's
    enabled: false
    white_mm: 0.03
    wander_mm: 0.0
    wander_steps: 10.0
  tension_friction:           # 9. tendon friction growing with tension (capstan), compliant pads
    enabled: false
    tension_fraction: 0.05
    pad_timeconst_s: 0.004
  stick_slip:                 # 10. random breakaway friction and rare slips
    enabled: false
    breakaway_spread: 0.1
    slip_per_step: 0.002
    slip_mm: 1.5
  creep:                      # 11. tendon creep under load, servo hunting
    enabled: false
    rate_mm_per_min: 0.05
    hunting_units: 0.0
stepping:                     # settle: the project's; fixed: a 10 Hz loop that does not wait (the reference data's)
  mode: settle
  period_ms: 100.0
  latency_ms: 30.0
  servo_tau_ms: 100.0
events: []                    # 6. scripted disturbances, e.g. configs/scenarios/bump.yaml
