# mvnav-cliff --pioneer: the closed loop with the real tools (simulated Pioneer on a pty,
# camera frames rendered from its true pose into a FIFO); see scripts/cliff_pioneer.sh.
if(NOT TARGET mvnav-cliff OR NOT TARGET mvnav-pioneer-sim)
  return()
endif()
foreach(speed 20 50)
  set(name "tools: mvnav-cliff --pioneer drives the simulated robot at ${speed} cm/s and stops it before the edge")
  add_test(NAME "${name}"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/cliff_pioneer.sh $<TARGET_FILE:mvnav-pioneer-sim>
                   $<TARGET_FILE:mvnav-cliff> ${MVNAV_TOOL_TMP}/cliff_pioneer_${speed} ${speed})
  set_tests_properties("${name}" PROPERTIES TIMEOUT 90 PASS_REGULAR_EXPRESSION "(^|\n)OK\n"
                       FAIL_REGULAR_EXPRESSION "FAIL:" RUN_SERIAL TRUE)
endforeach()
add_test(NAME "tools: mvnav-cliff --drive-cm-s without --pioneer is refused"
         COMMAND $<TARGET_FILE:mvnav-cliff> /dev/null --drive-cm-s 20)
set_tests_properties("tools: mvnav-cliff --drive-cm-s without --pioneer is refused" PROPERTIES
  PASS_REGULAR_EXPRESSION "--drive-cm-s and --wheel-log need --pioneer DEV")
