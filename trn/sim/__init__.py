"""Simulation: measurement sources along a truth trajectory, and the Monte Carlo that runs the filter."""
