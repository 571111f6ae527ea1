# Benchmarks: daemon.
