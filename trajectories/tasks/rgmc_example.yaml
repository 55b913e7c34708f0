# A task file in the format of the in-hand manipulation track of the Robotic Grasping and
# Manipulation Competition: waypoints [x, y, z] in metres, relative to the object's start position
# (this one made up for the example, not one of the competition's). Its waypoints span 5 cm, far
# beyond the Model O's reach around a grasp; scaled into the reachable box:
#     selfid trace trajectories/tasks/rgmc_example.yaml --session S --scale 0.2
# Without --scale it is refused with one line naming the first waypoint outside the box.
name: rgmc_example
description: five waypoints in the x-y plane of the camera, within a 5 cm square
waypoints:
  - [0.020, 0.000, 0.0]
  - [0.020, 0.015, 0.0]
  - [-0.010, 0.025, 0.0]
  - [-0.025, -0.010, 0.0]
  - [0.000, -0.020, 0.0]
