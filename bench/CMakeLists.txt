# Benchmarks and peer comparisons; never part of the default test run.
add_subdirectory(recognition)
add_subdirectory(stereo)
add_subdirectory(daemon)
add_subdirectory(gige)
add_subdirectory(match2d)
add_subdirectory(protocols)
