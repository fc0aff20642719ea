# mvnav-cliff on FIFOs: a FIFO nobody opens is refused after --open-timeout-s, SIGTERM and
# SIGINT end it at once while it waits and while it runs (scripts/cliff_fifo.sh); a camera
# stall raises PANIC while it lasts, and a steady stream raises none (scripts/cliff_stall.sh).
if(NOT TARGET mvnav-cliff)
  return()
endif()
foreach(mode open-timeout open:TERM open:INT running:TERM running:INT)
  string(REPLACE ":" "-" dirname "${mode}")
  set(name "tools: mvnav-cliff on a FIFO: ${mode}")
  add_test(NAME "${name}" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/cliff_fifo.sh $<TARGET_FILE:mvnav-cliff>
                                  ${MVNAV_TOOL_TMP}/cliff_fifo_${dirname} ${mode})
  set_tests_properties("${name}" PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "(^|\n)OK\n" FAIL_REGULAR_EXPRESSION "FAIL:")
endforeach()
if(NOT TARGET mvnav-pioneer-sim)
  return()
endif()
set(STALL_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/scripts/cliff_stall.sh)
foreach(case "stall|a 1 s camera stall at 25 cm/s is PANIC within 0.3 s and stops the robot"
             "steady|the same stream without the stall: no PANIC, SIGTERM stops the robot")
  string(REPLACE "|" ";" case "${case}")
  list(GET case 0 mode)
  list(GET case 1 what)
  set(name "tools: mvnav-cliff --pioneer: ${what}")
  add_test(NAME "${name}" COMMAND bash ${STALL_SCRIPT} $<TARGET_FILE:mvnav-pioneer-sim> $<TARGET_FILE:mvnav-cliff>
                                  ${MVNAV_TOOL_TMP}/cliff_stall_${mode} ${mode})
  set_tests_properties("${name}" PROPERTIES TIMEOUT 90 PASS_REGULAR_EXPRESSION "(^|\n)OK\n"
                       FAIL_REGULAR_EXPRESSION "FAIL:" RUN_SERIAL TRUE)
endforeach()
