"""``kac-bench``, by the stages a run passes through: see docs/ARCHITECTURE.md, "Benchmarks"."""
