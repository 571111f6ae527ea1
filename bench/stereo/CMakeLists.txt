# Benchmarks: stereo.
