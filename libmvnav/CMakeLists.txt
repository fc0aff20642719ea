configure_file(include/mvnav/version.hpp.in ${PROJECT_BINARY_DIR}/generated/include/mvnav/version.hpp @ONLY)

# mvnav_setup_library(target export_name): alias, includes, C++20, warnings.
function(mvnav_setup_library target export_name)
  add_library(mvnav::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name} VERSION ${PROJECT_VERSION}
                                             POSITION_INDEPENDENT_CODE ON)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  mvnav_enable_warnings(${target})
endfunction()

# Pure core: Eigen and the standard library only.
file(GLOB MVNAV_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp)
add_library(mvnav_core ${MVNAV_CORE_SOURCES})
mvnav_setup_library(mvnav_core core)
target_link_libraries(mvnav_core PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
set(exported mvnav_core)

# mvnav/export.hpp: MVNAV_API marks the public API, visibility("default") in a shared build
# (the rest stays hidden), empty in a static one; generated, so the installed header knows
# its kind and consumers need no flag. One header serves every mvnav_* target: on ELF,
# exporting and importing are the same attribute (a DLL build would need one per target).
include(GenerateExportHeader)
generate_export_header(mvnav_core BASE_NAME mvnav EXPORT_MACRO_NAME MVNAV_API
                       INCLUDE_GUARD_NAME MVNAV_EXPORT_HPP
                       EXPORT_FILE_NAME ${PROJECT_BINARY_DIR}/generated/include/mvnav/export.hpp)

# Output files (atomic ".part" commits, FIFOs and devices written in place): POSIX, no FFmpeg.
# Calibration files (ROS camera_info, OpenCV YAML): yaml-cpp, private to the library.
# Trajectory files (CSV, TUM, KITTI), the simulator's truth CSV, batches; frame streams, symlinks.
add_library(mvnav_io src/io/output_target.cpp src/io/camera_info.cpp src/io/trajectory_writer.cpp
  src/io/truth_csv.cpp src/io/batch.cpp src/io/output_file.cpp src/io/frame_stream.cpp src/io/symlink.cpp)
mvnav_setup_library(mvnav_io io)
target_link_libraries(mvnav_io PUBLIC mvnav_core PRIVATE fmt::fmt ${MVNAV_YAML_CPP_TARGET})
list(APPEND exported mvnav_io)

# Floor simulator: pure rendering (no FFmpeg); encoding goes through mvnav::av.
file(GLOB MVNAV_SIM_SOURCES CONFIGURE_DEPENDS src/sim/*.cpp)
if(MVNAV_SIM_SOURCES)
  add_library(mvnav_sim ${MVNAV_SIM_SOURCES})
  mvnav_setup_library(mvnav_sim sim)
  # PRIVATE io: the closed loop's camera streams its frames (camera_stream.hpp).
  target_link_libraries(mvnav_sim PUBLIC mvnav_core PRIVATE mvnav_io fmt::fmt)
  list(APPEND exported mvnav_sim)
endif()

if(MVNAV_WITH_FFMPEG)
  add_library(mvnav_av
    src/av/cliff_session.cpp
    src/av/field_input.cpp
    src/av/image_io.cpp
    src/av/interval_encoder.cpp
    src/av/interval_odometry.cpp
    src/av/live_cliff_watch.cpp
    src/av/live_source.cpp
    src/av/mv_encoder.cpp
    src/av/mv_source.cpp
    src/av/odometry_job.cpp
    src/av/odometry_session.cpp
    src/av/picture_files.cpp
    src/av/polled_input.cpp
    src/av/record.cpp
    src/av/sim_recording.cpp
    src/av/util.cpp
    src/av/v4l2_controls.cpp
    src/av/video_writer.cpp)
  mvnav_setup_library(mvnav_av av)
  # PUBLIC sim: a simulated run's recording (sim_recording.hpp) encodes its frames; PUBLIC
  # viz: a live watch's session (cliff_session.hpp) feeds its pictures.
  target_link_libraries(mvnav_av PUBLIC mvnav_core mvnav_sim mvnav_viz PRIVATE mvnav_io fmt::fmt PkgConfig::FFMPEG
                        ${CMAKE_DL_LIBS})
  target_include_directories(mvnav_av PRIVATE ${AVDEVICE_INCLUDE_DIRS})
  list(APPEND exported mvnav_av)
endif()

# Pictures (overlays, SVG maps and charts): drawing only, no FFmpeg (mvnav::av encodes them).
file(GLOB MVNAV_VIZ_SOURCES CONFIGURE_DEPENDS src/viz/*.cpp)
add_library(mvnav_viz ${MVNAV_VIZ_SOURCES})
mvnav_setup_library(mvnav_viz viz)
target_link_libraries(mvnav_viz PUBLIC mvnav_core PRIVATE fmt::fmt)
list(APPEND exported mvnav_viz)

# Pioneer 2 serial driver and simulated robot: POSIX termios inside, mvnav::core for Pose2.
if(MVNAV_WITH_PIONEER)
  file(GLOB MVNAV_PIONEER_SOURCES CONFIGURE_DEPENDS src/pioneer/*.cpp)
  add_library(mvnav_pioneer ${MVNAV_PIONEER_SOURCES})
  mvnav_setup_library(mvnav_pioneer pioneer)
  target_link_libraries(mvnav_pioneer PUBLIC mvnav_core PRIVATE fmt::fmt)
  list(APPEND exported mvnav_pioneer)
endif()

set(MVNAV_EXPORTED_TARGETS ${exported} PARENT_SCOPE)
