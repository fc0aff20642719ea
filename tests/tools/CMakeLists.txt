# Tool tests: each file here is a CMake fragment adding ctest entries for one tool.
# Variables available: MVNAV_TESTDATA_DIR, MVNAV_TOOL_TMP (scratch dir), and the tool
# targets ($<TARGET_FILE:mvnav-odom> ...).
set(MVNAV_TOOL_TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${MVNAV_TOOL_TMP})
file(GLOB fragments CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${fragments})
  include(${f})
endforeach()
