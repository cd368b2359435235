"""Optional peers of the benchmark: other people's solvers of the same scenes."""
