# Benchmarks: built with the tests, run by hand (never by ctest). See each file's header.
if(TARGET mvnav::av)
  add_executable(mvnav_bench_av bench_av.cpp)
  target_link_libraries(mvnav_bench_av PRIVATE mvnav::io mvnav::av fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_av)
endif()

# The thesis' odometry experiment (Tables 7.1-7.4) in simulation; see bench_odometry.cpp.
if(TARGET mvnav::sim AND TARGET mvnav::av)
  add_executable(mvnav_bench_odometry bench_odometry.cpp bench_charts.cpp)
  target_link_libraries(mvnav_bench_odometry PRIVATE mvnav::io mvnav::sim mvnav::av mvnav::viz fmt::fmt)
  target_compile_definitions(mvnav_bench_odometry PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_bench_odometry)
endif()

# The thesis' precipice experiments (Tables 7.5-7.7) in simulation; see bench_precipice.cpp.
if(TARGET mvnav::sim AND TARGET mvnav::av)
  add_executable(mvnav_bench_precipice bench_precipice.cpp bench_charts.cpp)
  target_link_libraries(mvnav_bench_precipice PRIVATE mvnav::io mvnav::sim mvnav::av mvnav::viz mvnav_cliff_scenario fmt::fmt)
  target_compile_definitions(mvnav_bench_precipice PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_bench_precipice)
endif()

# The live path (LiveSource): frames/s and latency, raw frames through the encoder and H.264
# decoded directly; see bench_live.cpp.
if(TARGET mvnav::av AND TARGET mvnav_test_media)
  add_executable(mvnav_bench_live bench_live.cpp)
  target_link_libraries(mvnav_bench_live PRIVATE mvnav::io mvnav::av mvnav_test_media fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_live)
endif()

# Table 7.5 re-run closed loop (simulated Pioneer + serial protocol + renderer from the true
# pose); see bench_closed_loop.cpp and tests/support/closed_loop.hpp.
if(TARGET mvnav_loop_support)
  add_executable(mvnav_bench_closed_loop bench_closed_loop.cpp)
  target_link_libraries(mvnav_bench_closed_loop PRIVATE mvnav::io mvnav_loop_support fmt::fmt)
  target_compile_definitions(mvnav_bench_closed_loop PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_bench_closed_loop)
endif()

# Dead reckoning: a 4 m square and arcs, thesis and planar side by side, return error, APE
# and RPE (trajectory_metrics.hpp); see bench_square.cpp.
if(TARGET mvnav::sim AND TARGET mvnav::av)
  add_executable(mvnav_bench_square bench_square.cpp)
  target_link_libraries(mvnav_bench_square PRIVATE mvnav::io mvnav::sim mvnav::av fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_square)
endif()

# The numbers behind the planar estimator's choices: record short runs once, replay them
# through PlanarOdometry with parameter variants; see bench_planar_tuning.cpp.
if(TARGET mvnav::sim AND TARGET mvnav::av)
  add_executable(mvnav_bench_planar_tuning bench_planar_tuning.cpp)
  target_link_libraries(mvnav_bench_planar_tuning PRIVATE mvnav::io mvnav::sim mvnav::av fmt::fmt)
  target_compile_definitions(mvnav_bench_planar_tuning PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_bench_planar_tuning)
endif()

# The peer in the same table: the default motion path next to OpenCV optical flow (Farneback,
# pyramidal LK, DIS) on the decoded frames, all through the same planar fit; see
# bench_flow_peer.cpp. Only when OpenCV is installed (bench-packages.txt): never a dependency
# of the library, the tools or the tests.
if(TARGET mvnav::av)
  find_package(OpenCV QUIET COMPONENTS core imgproc video)
  if(OpenCV_FOUND)
    add_executable(mvnav_bench_flow_peer bench_flow_peer.cpp)
    target_link_libraries(mvnav_bench_flow_peer PRIVATE mvnav::io mvnav::av fmt::fmt ${OpenCV_LIBS})
    target_include_directories(mvnav_bench_flow_peer SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    mvnav_enable_warnings(mvnav_bench_flow_peer)
  else()
    message(STATUS "OpenCV not found: mvnav_bench_flow_peer not built (tests/bench/bench-packages.txt)")
  endif()
endif()

# Precipice detection on any path (issue 18): approaches on arcs, from the side and head on,
# edge-free arcs, S-curves, turns in place and normal stops, planar and thesis methods; see
# bench_cliff_paths.cpp and tests/support/cliff_scenario.hpp.
if(TARGET mvnav_cliff_scenario)
  add_executable(mvnav_bench_cliff_paths bench_cliff_paths.cpp)
  target_link_libraries(mvnav_bench_cliff_paths PRIVATE mvnav_cliff_scenario fmt::fmt)
  mvnav_enable_warnings(mvnav_bench_cliff_paths)
endif()
