"""Configuration: the run configuration and presets, YAML into typed parameters with file:line
errors, trajectory files, the shipped resources."""
