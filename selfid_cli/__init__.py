"""selfid: non-parametric self-identification and MPC of in-hand manipulation.

The package is split in two layers:

* ``selfid_cli.core`` -- the algorithms of the paper (trajectory maths, exploration, the GP
  models, MPC and the control loop). Pure: no files, devices or terminal.
* everything else -- plants (MuJoCo simulation, real hardware), the session folder, the MCAP
  log, reports, sweeps and the command line.
"""

__version__ = "0.1.0"
