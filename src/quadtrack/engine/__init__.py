"""Simulation engine: Runge-Kutta tableaux, the compiled loop, results and ``simulate``."""
