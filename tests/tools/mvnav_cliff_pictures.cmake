# mvnav-cliff pictures: --overlay and --snapshot on the simulated edge approach (the clips
# of mvnav_cliff.cmake, fixture cliff_clips); the check script verifies the PNGs' size, the
# overlay video's frame count and size (decoded by mvnav-odom), and no .part left. And the
# refusals: a snapshot past the end, a missing snapshot directory, colliding snapshot names.
if(NOT TARGET mvnav-cliff OR NOT TARGET mvnav-sim OR NOT TARGET mvnav-odom)
  return()
endif()
set(CPIC_CLIPS ${MVNAV_TOOL_TMP}/cliff)
set(CPIC ${MVNAV_TOOL_TMP}/cliff_pictures)
file(MAKE_DIRECTORY ${CPIC})
add_test(NAME "tools: mvnav-cliff pictures of an edge approach (overlay, snapshots)"
  COMMAND ${CMAKE_COMMAND} -DCLIFF=$<TARGET_FILE:mvnav-cliff> -DODOM=$<TARGET_FILE:mvnav-odom>
          -DCLIP=${CPIC_CLIPS}/edge.mp4 -DOUT=${CPIC}/run -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_cliff_pictures.cmake)
set_tests_properties("tools: mvnav-cliff pictures of an edge approach (overlay, snapshots)" PROPERTIES
  FIXTURES_REQUIRED cliff_clips TIMEOUT 90)

add_test(NAME "tools: mvnav-cliff refuses a snapshot past the end (exit 3)"
  COMMAND ${CMAKE_COMMAND} -DCLIFF=$<TARGET_FILE:mvnav-cliff> -DRC=3
          "-DREGEX=--snapshot 500: '.*edge.mp4' has no such frame \\(the run's frames are 0..[0-9]+\\)"
          "-DARGS=${CPIC_CLIPS}/edge.mp4|-o|${CPIC}/past.csv|--snapshot|500|--snapshot-dir|${CPIC}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_message.cmake)
add_test(NAME "tools: mvnav-cliff refuses a missing snapshot directory (exit 4)"
  COMMAND ${CMAKE_COMMAND} -DCLIFF=$<TARGET_FILE:mvnav-cliff> -DRC=4
          "-DREGEX=--snapshot-dir '.*nodir' is not an existing directory"
          "-DARGS=${CPIC_CLIPS}/edge.mp4|--snapshot|3|--snapshot-dir|${CPIC}/nodir"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_message.cmake)
add_test(NAME "tools: mvnav-cliff refuses snapshot names that collide (exit 2)"
  COMMAND ${CMAKE_COMMAND} -DCLIFF=$<TARGET_FILE:mvnav-cliff> -DRC=2
          "-DREGEX=--snapshot-name 'one.png' has no \\{frame\\}"
          "-DARGS=${CPIC_CLIPS}/edge.mp4|--snapshot|3|--snapshot|4|--snapshot-dir|${CPIC}|--snapshot-name|one.png"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_message.cmake)
set_tests_properties("tools: mvnav-cliff refuses a snapshot past the end (exit 3)"
  "tools: mvnav-cliff refuses a missing snapshot directory (exit 4)"
  "tools: mvnav-cliff refuses snapshot names that collide (exit 2)" PROPERTIES FIXTURES_REQUIRED cliff_clips TIMEOUT 60)
add_test(NAME "tools: mvnav-cliff --help lists the picture flags" COMMAND $<TARGET_FILE:mvnav-cliff> --help)
set_tests_properties("tools: mvnav-cliff --help lists the picture flags" PROPERTIES
  PASS_REGULAR_EXPRESSION "--overlay.*--realtime to paint every frame.*--snapshot.*--snapshot-every.*--snapshot-dir.*--overlay-scale")
