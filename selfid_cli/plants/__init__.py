"""Plants: the things the loop acts on, behind the port of ``core/plant.py`` (Plant, Observation,
PlantStatus). ``registry`` knows the backends by name (and finds those of other packages by entry
point); ``sim`` (MuJoCo) and ``hardware`` (Dynamixel + camera) are imported only when asked for."""
