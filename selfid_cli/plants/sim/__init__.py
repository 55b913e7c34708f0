"""The simulated Model O (MuJoCo): a planar hand built from configs/sim.yaml and an object file."""
