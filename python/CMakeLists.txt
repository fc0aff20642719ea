# The Python module `mvnav` (pybind11 + numpy, both from Debian): a package directory
# build/python/mvnav/ (importable with PYTHONPATH=build/python), installed into Python's
# dist-packages with the library. Needs mvnav::av (FFmpeg) for its reader.
# On by default in a top-level build with FFmpeg (its reader is mvnav::av), off for the fuzzers.
if(MVNAV_MASTER_PROJECT AND MVNAV_WITH_FFMPEG AND NOT MVNAV_FUZZ)
  set(mvnav_python_default ON)
else()
  set(mvnav_python_default OFF)
endif()
option(MVNAV_BUILD_PYTHON "Build the Python module (python3-dev, python3-pybind11, python3-numpy)"
       ${mvnav_python_default})
if(NOT MVNAV_BUILD_PYTHON)
  return()
endif()
if(NOT MVNAV_WITH_FFMPEG)
  message(FATAL_ERROR "MVNAV_BUILD_PYTHON needs MVNAV_WITH_FFMPEG (the module reads videos through mvnav::av)")
endif()

# Debian's interpreter, the one python3-numpy and python3-pybind11 are installed for, not a
# python3 earlier in PATH (pyenv, a venv); -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(MVNAV_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/mvnav)
pybind11_add_module(mvnav_python MODULE
  src/module.cpp
  src/errors.cpp
  src/frames.cpp
  src/camera.cpp
  src/pipeline.cpp
  src/odom_rows.cpp)
target_link_libraries(mvnav_python PRIVATE mvnav::av mvnav::io mvnav::core fmt::fmt)
target_include_directories(mvnav_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
set_target_properties(mvnav_python PROPERTIES OUTPUT_NAME _mvnav LIBRARY_OUTPUT_DIRECTORY ${MVNAV_PYTHON_DIR})
mvnav_enable_warnings(mvnav_python)

# The pure-Python part of the package, next to the extension.
set(MVNAV_PYTHON_FILES mvnav/__init__.py)
foreach(f ${MVNAV_PYTHON_FILES})
  configure_file(${f} ${PROJECT_BINARY_DIR}/python/${f} COPYONLY)
endforeach()

if(MVNAV_INSTALL)
  # Debian's layout: Python3_SITEARCH (/usr/lib/python3/dist-packages) for the system prefix,
  # else <prefix>/lib/python3.X/dist-packages (on Debian's sys.path for /usr/local and /usr).
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" AND Python3_SITEARCH MATCHES "^/usr/")
    file(RELATIVE_PATH default_dir /usr ${Python3_SITEARCH})
  else()
    set(default_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  endif()
  set(MVNAV_PYTHON_INSTALL_DIR ${default_dir} CACHE STRING
      "Where the mvnav Python package is installed (relative to the prefix, or absolute)")
  # Should the libraries become shared, the installed module finds them from where it lies.
  if(NOT IS_ABSOLUTE "${MVNAV_PYTHON_INSTALL_DIR}")
    file(RELATIVE_PATH to_libdir /prefix/${MVNAV_PYTHON_INSTALL_DIR}/mvnav /prefix/${CMAKE_INSTALL_LIBDIR})
    set_target_properties(mvnav_python PROPERTIES INSTALL_RPATH "$ORIGIN/${to_libdir}")
  endif()
  install(TARGETS mvnav_python LIBRARY DESTINATION ${MVNAV_PYTHON_INSTALL_DIR}/mvnav)
  install(FILES ${MVNAV_PYTHON_FILES} DESTINATION ${MVNAV_PYTHON_INSTALL_DIR}/mvnav)
endif()

if(MVNAV_BUILD_TESTS)
  include(${PROJECT_SOURCE_DIR}/tests/python/tests.cmake)
endif()
