find_package(CLI11 REQUIRED)

add_library(mvnav_tool_common STATIC common/cli_common.cpp common/field_input.cpp common/camera_options.cpp common/odometry_options.cpp
  common/interrupt.cpp common/live_options.cpp common/precipice_options.cpp common/snapshot_options.cpp
  common/setup_file.cpp common/picture_files.cpp common/flag_group.cpp)
target_include_directories(mvnav_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(mvnav_tool_common PUBLIC mvnav::core mvnav::io mvnav::av mvnav::viz CLI11::CLI11 fmt::fmt)
mvnav_enable_warnings(mvnav_tool_common)

# mvnav_add_tool(name LIBS ...): one executable from <name>/*.cpp, installed to bin/.
function(mvnav_add_tool name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE mvnav_tool_common ${ARG_LIBS} CLI11::CLI11 fmt::fmt)
  mvnav_enable_warnings(${name})
  if(MVNAV_INSTALL)
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()

mvnav_add_tool(mvnav-odom LIBS mvnav::av mvnav::viz)
mvnav_add_tool(mvnav-capture LIBS mvnav::av)
mvnav_add_tool(mvnav-calibrate LIBS mvnav::av)
if(TARGET mvnav_sim)
  mvnav_add_tool(mvnav-sim LIBS mvnav::sim mvnav::av)
endif()
if(TARGET mvnav_pioneer)
  mvnav_add_tool(mvnav-cliff LIBS mvnav::av mvnav::pioneer mvnav::viz)  # --pioneer: drive and stop a robot
  mvnav_add_tool(mvnav-pioneer LIBS mvnav::pioneer)
  mvnav_add_tool(mvnav-pioneer-sim LIBS mvnav::pioneer mvnav::sim mvnav::av)  # sim: --render-to
endif()
