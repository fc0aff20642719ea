# mvnav-odom on the live path (a camera's; no camera here: the sample through --live, a
# missing /dev/video99, a truncated file, and FIFOs of raw frames): the same rows as the
# file, --frames, a lost input marked incomplete and exit 3, SIGINT ending a run with complete
# output (scripts/odom_live.sh).
set(ODOM_LIVE_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/scripts/odom_live.sh)
foreach(case "file|--live on the sample gives the file's rows and vector log, --frames 10 its first 10"
             "missing|a missing camera is exit 3 naming the device, no output left"
             "lost|an input lost mid-run is exit 3, its rows marked incomplete"
             "fifo|raw frames on a FIFO with --frames 12: the rows of the same frames from a file"
             "fifo-lost|a FIFO whose writer stops is exit 3 naming it, its rows marked incomplete"
             "fifo-int|SIGINT ends a FIFO run with exit 0 and complete output")
  string(REPLACE "|" ";" case "${case}")
  list(GET case 0 mode)
  list(GET case 1 what)
  set(name "tools: mvnav-odom live: ${what}")
  add_test(NAME "${name}" COMMAND bash ${ODOM_LIVE_SCRIPT} ${ODOM} ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4
                                  ${MEDIA}/truncated.avi ${MVNAV_TOOL_TMP}/odom_live_${mode} ${mode})
  set_tests_properties("${name}" PROPERTIES FIXTURES_REQUIRED tool_media TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "(^|\n)OK\n" FAIL_REGULAR_EXPRESSION "FAIL:")
endforeach()
