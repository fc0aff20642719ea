cmake_minimum_required(VERSION 3.20)
# Installs the Python package alone (-DBUILD_DIR=build) into -DPREFIX=dir and imports it from
# there, away from the build tree (-DPYTHON=interpreter -DSUBDIR=lib/python3.X/dist-packages).
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} -DCMAKE_INSTALL_PREFIX=${PREFIX} -P ${BUILD_DIR}/python/cmake_install.cmake
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "installing the Python package into ${PREFIX} failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PREFIX}/${SUBDIR} ${PYTHON} -c
                        "import mvnav; print(mvnav.__file__, mvnav.__version__, mvnav.CameraSetup().height_m)"
                WORKING_DIRECTORY ${PREFIX} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^${PREFIX}/${SUBDIR}/mvnav/__init__.py")
  message(FATAL_ERROR "the installed package does not import from ${PREFIX}/${SUBDIR}: ${out}${err}")
endif()
message("${out}")
