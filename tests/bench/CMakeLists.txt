# Benchmarks: built with the tests, run by hand (never by ctest). See each file's header.
if(TARGET mvnav::av)
  add_executable(mvnav_bench_av bench_av.cpp)
  target_link_libraries(mvnav_bench_av PRIVATE mvnav::av fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_av)
endif()
