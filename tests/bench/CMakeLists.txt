# Benchmarks: built with the tests, run by hand (never by ctest).
