# Benchmarks: built with the tests, run by hand (never by ctest). See each file's header.
if(TARGET mvnav::av)
  add_executable(mvnav_bench_av bench_av.cpp)
  target_link_libraries(mvnav_bench_av PRIVATE mvnav::av fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_av)
endif()

# The thesis' odometry experiment (Tables 7.1-7.4) in simulation; see bench_odometry.cpp.
if(TARGET mvnav::sim AND TARGET mvnav::av)
  add_executable(mvnav_bench_odometry bench_odometry.cpp)
  target_link_libraries(mvnav_bench_odometry PRIVATE mvnav::sim mvnav::av fmt::fmt)
  target_compile_definitions(mvnav_bench_odometry PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_bench_odometry)
endif()
