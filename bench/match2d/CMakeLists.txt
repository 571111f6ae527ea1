# Benchmarks: match2d.
