"""Experiments: experiment files (named axes, checked whole), the sweep engine, the plant check."""
