"""Compiled kernels of the agents: one equation each, with its readable NumPy twin."""
