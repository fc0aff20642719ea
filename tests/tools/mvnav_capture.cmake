# mvnav-capture: a file through the live path (--realtime) to a complete, decodable video
# plus its motion-vector log; Ctrl-C (SIGINT) still leaves a complete file.
if(NOT TARGET mvnav-capture OR NOT TARGET mvnav-cliff OR NOT TARGET mvnav-sim)
  return()
endif()
find_program(MVNAV_TIMEOUT_EXE timeout)
set(CAPTURE $<TARGET_FILE:mvnav-capture>)
set(CAP_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_capture.cmake)
set(CAP_TMP ${MVNAV_TOOL_TMP}/cliff)  # the clips of mvnav_cliff.cmake (fixture cliff_clips)

# capture_check(name rc regex video extra-defines args...)
function(capture_check name rc regex video defs)
  string(REPLACE ";" "|" args "${ARGN}")
  add_test(NAME "tools: mvnav-capture ${name}"
    COMMAND ${CMAKE_COMMAND} -DCAPTURE=${CAPTURE} -DODOM=$<TARGET_FILE:mvnav-odom> "-DARGS=${args}" -DRC=${rc}
            "-DREGEX=${regex}" -DVIDEO=${CAP_TMP}/${video} ${defs} -P ${CAP_SCRIPT})
  set_tests_properties("tools: mvnav-capture ${name}" PROPERTIES FIXTURES_REQUIRED cliff_clips TIMEOUT 60)
endfunction()

# flat.mp4 holds 36 frames (0.5 s still + 3 s at 10 fps, frames 0..35).
capture_check("records a file --realtime: video and mv log, all frames" 0
  "re-encoded with mpeg4.*36 frames, [0-9.]+ frames/s, 0 dropped" rec.mp4 "-DLOG=${CAP_TMP}/rec.csv;-DFRAMES=36"
  ${CAP_TMP}/flat.mp4 --realtime)
capture_check("--frames 7 records exactly 7 frames" 0 "7 frames" rec7.mkv "-DFRAMES=7" ${CAP_TMP}/flat.mp4 --frames 7)
# SIGINT once the log holds about 3 frames of vectors (~12 KB each).
capture_check("stopped by SIGINT leaves a complete file" 0 "interrupted; '.*rec_int.mkv' is complete" rec_int.mkv
  "-DLOG=${CAP_TMP}/rec_int.csv;-DMIN_FRAMES=3;-DMAX_FRAMES=25;-DINT_AFTER_LOG_BYTES=36000"
  ${CAP_TMP}/flat.mp4 --realtime)
capture_check("refuses a missing camera" 3 "camera '/dev/video99' does not exist" never.mp4 "" /dev/video99)
capture_check("refuses an output in a missing directory" 4 "directory '.*nowhere' does not exist" nowhere/x.mp4 ""
  ${CAP_TMP}/flat.mp4)
capture_check("keeps what it recorded when the input is lost" 3
  "ended after [0-9]+ of its [0-9]+ frames.*frames recorded before are in" rec_cut.mp4 "-DMIN_FRAMES=3;-DMAX_FRAMES=30"
  ${CAP_TMP}/cut.avi)
