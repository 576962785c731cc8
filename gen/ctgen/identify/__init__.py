"""Identify: excitation trajectories and base-parameter identification from logged data."""
