# Examples, written as a consumer writes them: they only use the installed API
# (mvnav::core, mvnav::av). Built in-tree with the project, or stand-alone:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.20)
if(NOT DEFINED PROJECT_NAME)
  project(mvnav_examples LANGUAGES CXX)
  find_package(mvnav REQUIRED)
endif()

add_executable(mvnav_example_field_stats field_stats.cpp)
target_link_libraries(mvnav_example_field_stats PRIVATE mvnav::core)

if(TARGET mvnav::av)
  add_executable(mvnav_example_decode_vectors decode_vectors.cpp)
  target_link_libraries(mvnav_example_decode_vectors PRIVATE mvnav::av)
endif()

if(TARGET mvnav::av)
  add_executable(mvnav_example_quick_odometry quick_odometry.cpp)  # the README's example
  target_link_libraries(mvnav_example_quick_odometry PRIVATE mvnav::av)
  add_executable(mvnav_example_robot_loop robot_loop.cpp)
  target_link_libraries(mvnav_example_robot_loop PRIVATE mvnav::av)
  if(TARGET mvnav::pioneer)
    target_link_libraries(mvnav_example_robot_loop PRIVATE mvnav::pioneer)
    target_compile_definitions(mvnav_example_robot_loop PRIVATE MVNAV_EXAMPLE_PIONEER)
  endif()
endif()
