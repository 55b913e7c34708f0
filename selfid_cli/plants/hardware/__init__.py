"""The real Yale OpenHand Model O: Dynamixel servos (dynamixel-sdk) and a top camera tracking an
AprilTag on the object (opencv-python-headless + pupil-apriltags). See docs/hardware.md.

The SDKs are imported lazily, inside the functions that need them, with an error that names the
install command; the simulated plant never needs them.
"""
