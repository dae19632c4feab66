"""Compiled loops over the kernels: the one step body and the fused trial loop."""
