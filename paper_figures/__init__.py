"""Figures, tables and aggregate statistics drawn from ``results/``."""
