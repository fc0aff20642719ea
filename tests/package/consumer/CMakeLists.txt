# A downstream project: finds the installed (or build-tree) package and links its targets.
cmake_minimum_required(VERSION 3.20)
project(mvnav_consumer LANGUAGES CXX)
find_package(mvnav 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mvnav::core mvnav::io mvnav::av)
