"""Plants: the things the loop acts on. ``base`` holds the one interface every backend implements;
``sim`` (MuJoCo) and ``hardware`` (Dynamixel + camera) are imported only when asked for."""
