# mvnav-cliff: the live path (--realtime) on simulated approaches to an edge and on an
# edge-free run, --stop-on-panic's exit code, and every way the input can fail.
if(NOT TARGET mvnav-cliff OR NOT TARGET mvnav-sim)
  return()
endif()
set(CLIFF $<TARGET_FILE:mvnav-cliff>)
set(CLIFF_TMP ${MVNAV_TOOL_TMP}/cliff)
file(MAKE_DIRECTORY ${CLIFF_TMP})
set(CLIFF_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_cliff.cmake)
# The clips, made at test time (see scripts/make_cliff_clips.cmake).
add_test(NAME "tools: mvnav-cliff makes its clips"
  COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:mvnav-sim> -DDIR=${CLIFF_TMP}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/make_cliff_clips.cmake)
set_tests_properties("tools: mvnav-cliff makes its clips" PROPERTIES FIXTURES_SETUP cliff_clips)

# cliff_check(name rc stderr-regex mode args...)
function(cliff_check name rc regex mode)
  string(REPLACE ";" "|" args "${ARGN}")
  string(MAKE_C_IDENTIFIER "${name}" csv_id)  # one CSV per test: tests run in parallel
  add_test(NAME "tools: mvnav-cliff ${name}"
    COMMAND ${CMAKE_COMMAND} -DCLIFF=${CLIFF} "-DARGS=${args}" -DRC=${rc} "-DREGEX=${regex}" -DMODE=${mode}
            -DCSV=${CLIFF_TMP}/out_${csv_id}.csv -DTRUTH=${CLIFF_TRUTH} -DMIN_EDGE_CM=15 -P ${CLIFF_SCRIPT})
  set_tests_properties("tools: mvnav-cliff ${name}" PROPERTIES FIXTURES_REQUIRED cliff_clips TIMEOUT 60)
endfunction()

set(CLIFF_TRUTH ${CLIFF_TMP}/edge_truth.csv)
cliff_check("--realtime --stop-on-panic stops at the edge with exit 10" 10
  "PANIC at frame [0-9]+ .*stopping \\(exit 10\\)" panic ${CLIFF_TMP}/edge.mp4 --realtime --stop-on-panic)
cliff_check("a file frame by frame: planar, PANIC at the edge, exit 10" 10
  "planar odometry, planar precipice detector. the file is read frame by frame.*PANIC at frame [0-9]+ .*edge.*stopping"
  panic ${CLIFF_TMP}/edge.mp4 --stop-on-panic)
cliff_check("--method thesis keeps the thesis' detector: PANIC at the edge" 10
  "thesis odometry, held-reference precipice detector.*PANIC at frame [0-9]+ .*stopping" panic
  ${CLIFF_TMP}/edge.mp4 --method thesis --stop-on-panic)
set(CLIFF_TRUTH "")
cliff_check("--realtime on an edge-free run: no PANIC, exit 0" 0 "[0-9]+ frames, 0 PANIC, latency" clear
  ${CLIFF_TMP}/flat.mp4 --realtime --stop-on-panic)
cliff_check("on a file truncated mid-run: LOST/PANIC row, exit 3" 3
  "PANIC: the input was lost mid-run\nmvnav-cliff: error: '.*cut.avi' ended after [0-9]+ of its [0-9]+ frames" lost
  ${CLIFF_TMP}/cut.avi --realtime)
cliff_check("refuses a missing camera at once" 3
  "mvnav-cliff: error: camera '/dev/video99' does not exist: no such device" none /dev/video99)
cliff_check("refuses an unknown pixel format" 2 "--pixel-format yuv9000: pixel format 'yuv9000' is neither" none
  /dev/video99 --pixel-format yuv9000)
cliff_check("refuses an unknown odometry method" 2 "--method: .*planarx" none ${CLIFF_TMP}/flat.mp4 --method planarx)
cliff_check("refuses a bad precipice parameter" 2 "patch_ratio" none ${CLIFF_TMP}/flat.mp4 --patch-ratio 1.5)
cliff_check("refuses a speed-up ratio below 1" 2 "speedup_ratio: expected a value >= 1" none ${CLIFF_TMP}/flat.mp4 --speedup-ratio 0.5)
set_tests_properties("tools: mvnav-cliff refuses a missing camera at once" PROPERTIES TIMEOUT 10)

add_test(NAME "tools: mvnav-cliff --help documents the CSV and exit 10" COMMAND ${CLIFF} --help)
set_tests_properties("tools: mvnav-cliff --help documents the CSV and exit 10" PROPERTIES
  PASS_REGULAR_EXPRESSION "frame,time_s,motion,watching,warning,panic,state,reason,latency_ms.*10 --stop-on-panic")

# A file is analysed frame by frame: one row per decoded frame, the same rows on every run,
# while two busy loops load both cores (scripts/cliff_repeat.sh).
add_test(NAME "tools: mvnav-cliff on a file under load: one row per frame, identical runs"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/cliff_repeat.sh ${CLIFF} ${CLIFF_TMP}/edge.mp4
          ${CLIFF_TMP}/edge_truth.csv ${CLIFF_TMP}/repeat)
set_tests_properties("tools: mvnav-cliff on a file under load: one row per frame, identical runs" PROPERTIES
  FIXTURES_REQUIRED cliff_clips TIMEOUT 120 RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "(^|\n)OK\n"
  FAIL_REGULAR_EXPRESSION "FAIL:")
