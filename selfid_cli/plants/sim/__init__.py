"""The simulated Model O (MuJoCo): a planar hand built from configs/sim.yaml and an object file."""

import os

# The simulated plant never renders with MuJoCo's OpenGL (the camera in the loop draws its frames
# with OpenCV): without this, `import mujoco` loads GLFW, about 50 ms of every command's start-up.
# A MUJOCO_GL the user set is kept.
os.environ.setdefault("MUJOCO_GL", "disable")
