# The Python module's tests (tests/python/test_*.py, unittest), run by Debian's python3 with
# the module from build/python; included by python/CMakeLists.txt. Each file is one ctest
# entry, named like the other layers' ("python: test_vectors").
file(GLOB mvnav_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/test_*.py)
set(mvnav_python_tmp ${PROJECT_BINARY_DIR}/tests/python_tmp)
file(MAKE_DIRECTORY ${mvnav_python_tmp})
foreach(test_file ${mvnav_python_tests})
  get_filename_component(name ${test_file} NAME_WE)
  add_test(NAME "python: ${name}" COMMAND ${Python3_EXECUTABLE} -m unittest -v ${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
  set(env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "MVNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
          "MVNAV_TESTDATA_DIR=${PROJECT_SOURCE_DIR}/tests/data" "MVNAV_TEST_TMP_DIR=${mvnav_python_tmp}")
  if(TARGET mvnav-odom)
    list(APPEND env "MVNAV_ODOM=$<TARGET_FILE:mvnav-odom>")
  endif()
  if(TARGET mvnav-sim)
    list(APPEND env "MVNAV_SIM=$<TARGET_FILE:mvnav-sim>")
  endif()
  set_tests_properties("python: ${name}" PROPERTIES ENVIRONMENT "${env}" LABELS python TIMEOUT 600)
endforeach()

# The installed package (what cmake --install puts into dist-packages) imports on its own.
if(MVNAV_INSTALL AND NOT IS_ABSOLUTE "${MVNAV_PYTHON_INSTALL_DIR}")
  add_test(NAME "python: the installed package imports"
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${mvnav_python_tmp}/prefix
                   -DSUBDIR=${MVNAV_PYTHON_INSTALL_DIR} -DPYTHON=${Python3_EXECUTABLE}
                   -P ${CMAKE_CURRENT_LIST_DIR}/check_install.cmake)
  set_tests_properties("python: the installed package imports" PROPERTIES LABELS python TIMEOUT 60)
endif()
