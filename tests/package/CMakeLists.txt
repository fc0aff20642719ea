# Packaging: install to a scratch prefix, then build a consumer with find_package(mvnav)
# and another with pkg-config, and run both. Also the build-tree package (fmt's way).
if(MVNAV_INSTALL)
  if(BUILD_SHARED_LIBS)
    set(kind shared)
    set(other_kind static)
    set(other_shared OFF)
  else()
    set(kind static)
    set(other_kind shared)
    set(other_shared ON)
  endif()
  set(check_args -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DGENERATOR=${CMAKE_GENERATOR}
                 -DEXAMPLES=${PROJECT_SOURCE_DIR}/examples -DVIDEO=${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4)
  add_test(NAME "package: install, find_package and pkg-config consumers"
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work
                   -DSHARED=${BUILD_SHARED_LIBS} ${check_args} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_package.cmake)
  set_tests_properties("package: install, find_package and pkg-config consumers" PROPERTIES TIMEOUT 300
                       LABELS "package;package-${kind}")
  # The other kind of library (shared when this build is static, and the reverse), built here
  # from the same sources, libraries only, then installed and consumed as above: both kinds
  # link and run in every full test run. The first run compiles the libraries (ccache helps).
  cmake_host_system_information(RESULT jobs QUERY NUMBER_OF_LOGICAL_CORES)
  set(other_test "package: ${other_kind} libraries (rebuilt), installed, find_package and pkg-config consumers")
  add_test(NAME ${other_test}
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/other-kind
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/other-kind-work -DSHARED=${other_shared}
                   -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -DWITH_FFMPEG=${MVNAV_WITH_FFMPEG}
                   -DWITH_PIONEER=${MVNAV_WITH_PIONEER} -DWERROR=${MVNAV_WERROR} -DJOBS=${jobs}
                   "-DTARGETS=${MVNAV_EXPORTED_TARGETS}" ${check_args}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_other_kind.cmake)
  set_tests_properties(${other_test} PROPERTIES TIMEOUT 1800 LABELS "package;package-${other_kind};package-other-kind")
  add_test(NAME "package: consumer against the build tree"
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   ${CMAKE_CURRENT_BINARY_DIR}/build-tree-consumer --build-generator ${CMAKE_GENERATOR}
                   --build-options -Dmvnav_DIR=${PROJECT_BINARY_DIR} --test-command consumer)
  set_tests_properties("package: consumer against the build tree" PROPERTIES PASS_REGULAR_EXPRESSION "h264=1")
endif()

# Every public header compiles on its own with only its target's include paths.
file(GLOB core_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/*.hpp)
file(GLOB av_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/av/*.hpp)
file(GLOB sim_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/sim/*.hpp)
file(GLOB viz_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/viz/*.hpp)
function(mvnav_header_check name lib)
  set(sources)
  foreach(h ${ARGN})
    get_filename_component(stem ${h} NAME_WE)
    set(cpp ${CMAKE_CURRENT_BINARY_DIR}/header_check/${name}_${stem}.cpp)
    file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/libmvnav/include ${h})
    file(WRITE ${cpp}.in "#include <${rel}>\n#include <${rel}>\n")
    configure_file(${cpp}.in ${cpp} COPYONLY)
    list(APPEND sources ${cpp})
  endforeach()
  if(sources)
    add_library(mvnav_header_check_${name} OBJECT ${sources})
    target_link_libraries(mvnav_header_check_${name} PRIVATE ${lib})
    mvnav_enable_warnings(mvnav_header_check_${name})
  endif()
endfunction()
mvnav_header_check(core mvnav::core ${core_headers})
if(TARGET mvnav::av)
  mvnav_header_check(av mvnav::av ${av_headers})
endif()
if(TARGET mvnav::sim)
  mvnav_header_check(sim mvnav::sim ${sim_headers})
endif()
if(TARGET mvnav::pioneer)
  file(GLOB pioneer_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/pioneer/*.hpp)
  mvnav_header_check(pioneer mvnav::pioneer ${pioneer_headers})
endif()
mvnav_header_check(viz mvnav::viz ${viz_headers})
file(GLOB io_headers ${PROJECT_SOURCE_DIR}/libmvnav/include/mvnav/io/*.hpp)
mvnav_header_check(io mvnav::io ${io_headers})
