# The simulated hand as hard as the real one (docs/sim.md, "The hardware profile"): every effect of
# configs/sim.yaml's `effects` applies. Use it with any command: --config configs/profiles/hardware.yaml
sim:
  profile: hardware
