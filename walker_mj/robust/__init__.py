"""Robustness sweeps (push, slope, mismatch, noise, torque limit) and their runner."""
