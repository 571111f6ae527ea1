# Benchmarks: gige.
