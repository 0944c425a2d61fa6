"""Exploring parameter space: sweeps, stability maps and the calibration search."""
