"""Figures and reports (the only part of quadtrack that imports Matplotlib)."""
