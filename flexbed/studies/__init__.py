"""Studies: campaigns, sweeps and their reports, benchmarks."""
