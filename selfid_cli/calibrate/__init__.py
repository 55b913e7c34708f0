"""Hand statistics and the simulated hand's calibration against a real one (issue 22).

``series``: a record of steps as the statistics read it; ``stats``: the statistics (pure numpy);
``readers``: selfid MCAP logs and the reference data's arrays as series; ``cli``: `selfid hand-stats`.
"""
