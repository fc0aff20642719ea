include(CMakePackageConfigHelpers)
set(MVNAV_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mvnav)

install(DIRECTORY ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/include/mvnav/version.hpp
              ${PROJECT_BINARY_DIR}/generated/include/mvnav/export.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mvnav)
install(TARGETS ${MVNAV_EXPORTED_TARGETS} EXPORT mvnavTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT mvnavTargets NAMESPACE mvnav:: DESTINATION ${MVNAV_CMAKE_DIR})
# The build tree is a usable package too (tests/package consumes it).
export(EXPORT mvnavTargets NAMESPACE mvnav:: FILE ${PROJECT_BINARY_DIR}/mvnavTargets.cmake)

set(MVNAV_CONFIG_WITH_FFMPEG ${MVNAV_WITH_FFMPEG})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mvnavConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mvnavConfig.cmake INSTALL_DESTINATION ${MVNAV_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mvnavConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mvnavConfig.cmake ${PROJECT_BINARY_DIR}/mvnavConfigVersion.cmake
        DESTINATION ${MVNAV_CMAKE_DIR})

set(MVNAV_PC_REQUIRES "eigen3")
if(MVNAV_WITH_FFMPEG)
  set(MVNAV_PC_LIBS "-lmvnav_av -lmvnav_viz -lmvnav_sim -lmvnav_io -lmvnav_core")
  set(MVNAV_PC_REQUIRES_PRIVATE "fmt yaml-cpp libavformat libavcodec libavutil libswscale")
else()
  set(MVNAV_PC_LIBS "-lmvnav_viz -lmvnav_sim -lmvnav_io -lmvnav_core")
  set(MVNAV_PC_REQUIRES_PRIVATE "fmt yaml-cpp")
endif()
if(MVNAV_WITH_PIONEER)
  set(MVNAV_PC_LIBS "-lmvnav_pioneer ${MVNAV_PC_LIBS}")
endif()
# A static library's private dependencies must reach the consumer's link line (plain
# `pkg-config --libs` leaves Requires.private out); a shared one names its own (DT_NEEDED).
if(NOT BUILD_SHARED_LIBS)
  string(APPEND MVNAV_PC_REQUIRES " ${MVNAV_PC_REQUIRES_PRIVATE}")
  set(MVNAV_PC_REQUIRES_PRIVATE "")
endif()
file(RELATIVE_PATH MVNAV_PC_UP /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${PROJECT_SOURCE_DIR}/cmake/mvnav.pc.in ${PROJECT_BINARY_DIR}/mvnav.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/mvnav.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
