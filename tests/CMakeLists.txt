find_package(Catch2 REQUIRED)
include(Catch)

add_library(mvnav_test_main STATIC support/main.cpp)
target_link_libraries(mvnav_test_main PUBLIC Catch2::Catch2)
target_include_directories(mvnav_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_features(mvnav_test_main PUBLIC cxx_std_20)

# Where tests find shared and generated data.
# Test inputs shipped in the repository (copied from the project's shared test data; see
# tests/data/*/SOURCES.md).
set(MVNAV_TESTDATA_DIR ${PROJECT_SOURCE_DIR}/tests/data)
set(MVNAV_TEST_DEFS MVNAV_TESTDATA_DIR="${MVNAV_TESTDATA_DIR}"
                    MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                    MVNAV_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# Per-test ctest timeout of the unit tests, s; sanitizer builds run several times slower.
set(MVNAV_TEST_TIMEOUT 300 CACHE STRING "ctest timeout of each unit test case, seconds")

# mvnav_add_test_dir(dir LIBS ...): one Catch2 executable per layer from dir/test_*.cpp.
function(mvnav_add_test_dir dir)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/test_*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target mvnav_test_${dir})
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE mvnav_test_main ${ARG_LIBS} fmt::fmt)
  target_compile_definitions(${target} PRIVATE ${MVNAV_TEST_DEFS})
  mvnav_enable_warnings(${target})
  # --warn NoTests: a name ctest cannot carry (a ';' splits it) would otherwise match nothing and pass.
  catch_discover_tests(${target} TEST_PREFIX "${dir}: " EXTRA_ARGS --warn NoTests
                       PROPERTIES TIMEOUT ${MVNAV_TEST_TIMEOUT})
endfunction()

mvnav_add_test_dir(core LIBS mvnav::core)
# The core's internal helpers (libmvnav/src/core/filters.hpp) are tested directly too.
target_include_directories(mvnav_test_core PRIVATE ${PROJECT_SOURCE_DIR}/libmvnav/src/core)
mvnav_add_test_dir(viz LIBS mvnav::viz)
mvnav_add_test_dir(io LIBS mvnav::io)
if(TARGET mvnav_sim)
  # One simulated precipice run (support/cliff_scenario.hpp): used by sim/ and bench/.
  add_library(mvnav_cliff_scenario STATIC support/cliff_scenario.cpp)
  target_include_directories(mvnav_cliff_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(mvnav_cliff_scenario PUBLIC mvnav::sim mvnav::av PRIVATE fmt::fmt)
  target_compile_definitions(mvnav_cliff_scenario PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_cliff_scenario)
  mvnav_add_test_dir(sim LIBS mvnav::sim mvnav::av mvnav_test_media mvnav_cliff_scenario)
endif()
if(TARGET mvnav_pioneer)
  mvnav_add_test_dir(pioneer LIBS mvnav::pioneer)
endif()
if(MVNAV_WITH_FFMPEG)
  # Test-only media writer (any FFmpeg encoder, for inputs the library must refuse).
  add_library(mvnav_test_media STATIC support/test_media.cpp)
  target_include_directories(mvnav_test_media PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(mvnav_test_media PUBLIC mvnav::core PRIVATE PkgConfig::FFMPEG)
  mvnav_add_test_dir(av LIBS mvnav::av mvnav_test_media)
endif()
# The closed loop in simulation (support/closed_loop.hpp): SimRobot + driver + renderer +
# encoder + odometry + precipice detector, on a virtual clock. Used by loop/ and bench/.
if(TARGET mvnav_pioneer AND TARGET mvnav_sim)
  add_library(mvnav_loop_support STATIC support/closed_loop.cpp)
  target_include_directories(mvnav_loop_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(mvnav_loop_support PUBLIC mvnav::sim mvnav::av mvnav::pioneer PRIVATE fmt::fmt)
  target_compile_definitions(mvnav_loop_support PRIVATE MVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  mvnav_enable_warnings(mvnav_loop_support)
  mvnav_add_test_dir(loop LIBS mvnav_loop_support)
endif()

if(MVNAV_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
add_subdirectory(package)
add_subdirectory(bench)
