# Benchmarks: recognition.
