# The real Yale OpenHand Model O (docs/hardware.md). Every field is described in
# selfid_cli/plants/hardware/config.py; values below are the lab's defaults for an XM430 hand.
servos:
  port: /dev/ttyUSB0          # the U2D2 adapter
  baud: 57600                 # factory setting of the XM430
  protocol: 2.0               # 2.0: XM430 (model xm430); 1.0: MX-28 / RX-28 (model mx28 / rx28)
  model: xm430
  motors:                     # ids as on the Model O: 0 abduction, 1 right finger, 2 left finger, 3 thumb
    - {id: 0, role: abduction, control: null, direction: 1, min: 0.0, max: 0.7, hold: 0.0}
    - {id: 1, role: finger_right, control: 0, direction: 1, min: 0.22, max: 0.92}
    - {id: 2, role: finger_left, control: 0, direction: 1, min: 0.13, max: 0.83}
    - {id: 3, role: thumb, control: 1, direction: 1, min: 0.27, max: 0.97}
  force_limit: 0.4            # current limit, fraction of stall (the lab's driver uses 0.4)
  profile_velocity_rpm: 30
  approach_rpm: 5.0           # a servo found outside its travel at start goes back in this slowly (with a warning)
  degrees_per_unit: 1.0       # one action unit = 1 degree of servo rotation (as in the simulator)
  max_step_units: 8.0         # a control never moves more than 8 degrees in one step
  grasp_floor: 0.0           # stop (grasp_weak) below this servo load, fraction of force_limit (0: off; docs/hardware.md)
  start: close                # close to start_units while you hold the object in place
  start_units: [60.0, 60.0]
  close_time_s: 3.0
  settle_timeout_s: 2.0
  poll_interval_s: 0.01
camera:
  source: "0"                 # index, /dev/videoN, a video file or a folder of images
  width: 1024
  height: 512
  fx: 800.0                   # from your calibration (docs/hardware.md, "Camera intrinsics")
  fy: 800.0
  cx: 512.0
  cy: 256.0
  distortion: [0.0, 0.0, 0.0, 0.0, 0.0]
  warmup_frames: 5
  flush_frames: 2             # frames dropped after each step (stale buffers)
tracker:
  family: tag36h11
  tag_id: 0
  tag_size_mm: 30.0           # the black square's edge (30 mm: 3-D POM error <= 0.43 mm at 0.3 m, docs/hardware.md)
  frames_per_observation: 5
  max_retry_frames: 30
  max_hamming: 0
  min_decision_margin: 20.0
  quad_decimate: 1.0           # 2 loses small tags and corner precision on the reference images (docs/hardware.md)
  refine_edges: true
  threads: 1
  frozen_frames: 3            # identical frames in a row: the camera feed is frozen, the run stops
  min_motion_mm: 0.05         # the tag must move at least this (and 4x the tracker's noise) with the servos ...
  motion_check_units: 20.0    # ... by the time the controls have moved this far (path), or the run stops
  motion_check_actions: 4     # ... and later, this many actions in a row that should each have moved it 3.5x that far, or the run stops
