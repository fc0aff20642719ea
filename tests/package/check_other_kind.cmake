# Builds the libraries of SOURCE_DIR as the other kind than the calling build's (SHARED=ON:
# shared ones) in BUILD_DIR, with the caller's compiler, launcher and options and no tools,
# tests or examples; then check_package.cmake installs that build and builds and runs the
# consumers and examples against it. BUILD_DIR is kept between runs, so a rerun is incremental.
set(options -DBUILD_SHARED_LIBS=${SHARED} -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
            -DMVNAV_BUILD_TOOLS=OFF -DMVNAV_BUILD_TESTS=OFF -DMVNAV_BUILD_EXAMPLES=OFF -DMVNAV_BUILD_PYTHON=OFF
            -DMVNAV_INSTALL=ON
            -DMVNAV_WITH_FFMPEG=${WITH_FFMPEG} -DMVNAV_WITH_PIONEER=${WITH_PIONEER} -DMVNAV_WERROR=${WERROR})
if(CXX_LAUNCHER)
  list(APPEND options -DCMAKE_CXX_COMPILER_LAUNCHER=${CXX_LAUNCHER})
endif()
# The build's own output goes to the test log, so a compile or link error shows there.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BUILD_DIR} -G ${GENERATOR} ${options}
                COMMAND_ERROR_IS_FATAL ANY)
set(targets)
foreach(t ${TARGETS})
  list(APPEND targets --target ${t})
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} ${targets} --parallel ${JOBS} COMMAND_ERROR_IS_FATAL ANY)
include(${CMAKE_CURRENT_LIST_DIR}/check_package.cmake)
