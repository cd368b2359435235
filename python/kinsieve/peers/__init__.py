"""Where the benchmark's peers used to live; they are now in :mod:`kinsieve.bench.peers`."""
