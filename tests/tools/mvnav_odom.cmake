# mvnav-odom: help, version, the motion-vector log, and refusal of bad input.
set(ODOM $<TARGET_FILE:mvnav-odom>)
set(MEDIA ${MVNAV_TOOL_TMP}/media)
file(MAKE_DIRECTORY ${MEDIA})
add_executable(mvnav_make_test_media ${PROJECT_SOURCE_DIR}/tests/support/make_test_media.cpp)
target_link_libraries(mvnav_make_test_media PRIVATE mvnav_test_media)
add_test(NAME "tools: make test media" COMMAND mvnav_make_test_media ${MEDIA})
set_tests_properties("tools: make test media" PROPERTIES FIXTURES_SETUP tool_media)

add_test(NAME "tools: mvnav-odom --help" COMMAND ${ODOM} --help)
set_tests_properties("tools: mvnav-odom --help" PROPERTIES PASS_REGULAR_EXPRESSION "INPUT.*--dump-mvs")
add_test(NAME "tools: mvnav-odom --version" COMMAND ${ODOM} --version)
set_tests_properties("tools: mvnav-odom --version" PROPERTIES PASS_REGULAR_EXPRESSION "${PROJECT_VERSION}")

# Dump a video's vectors, then read the log back as input: the same vector count.
add_test(NAME "tools: mvnav-odom --dump-mvs writes the log"
         COMMAND ${ODOM} ${MEDIA}/good.mp4 -o ${MEDIA}/good_odom.csv --dump-mvs ${MEDIA}/good_mvs.csv)
set_tests_properties("tools: mvnav-odom --dump-mvs writes the log" PROPERTIES
  FIXTURES_REQUIRED tool_media FIXTURES_SETUP tool_log PASS_REGULAR_EXPRESSION "[0-9]+ frames \\(mpeg4 video 160x128\\), distance")
add_test(NAME "tools: mvnav-odom reads its own log"
         COMMAND ${CMAKE_COMMAND} -DODOM=${ODOM} -DMEDIA=${MEDIA} -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_log_roundtrip.cmake)
set_tests_properties("tools: mvnav-odom reads its own log" PROPERTIES FIXTURES_REQUIRED "tool_media;tool_log")

# Bad input: a clear message naming the file, exit code 3 (input) or 2 (usage).
function(odom_refuses name expected_regex)
  add_test(NAME "tools: mvnav-odom refuses ${name}" COMMAND ${ODOM} ${ARGN})
  set_tests_properties("tools: mvnav-odom refuses ${name}" PROPERTIES FIXTURES_REQUIRED tool_media
    WILL_FAIL FALSE PASS_REGULAR_EXPRESSION "${expected_regex}" FAIL_REGULAR_EXPRESSION "internal error|Segmentation|Aborted")
endfunction()
# The regex checks the message; check_exit.cmake below checks the exit codes.
odom_refuses("a missing file" "mvnav-odom: error: cannot open '.*nope.mp4': No such file" ${MEDIA}/nope.mp4)
odom_refuses("a zero-byte file" "error: '.*empty.mp4' is empty \\(0 bytes\\)" ${MEDIA}/empty.mp4)
odom_refuses("a text file" "error: '.*text.mp4' is not a video FFmpeg can read" ${MEDIA}/text.mp4)
odom_refuses("a truncated mp4" "error: .*truncated.mp4" ${MEDIA}/truncated.mp4)
odom_refuses("a damaged h263 video" "error: '.*damaged_h263.avi': cannot decode frame [0-9]+: Invalid data found when processing input"
             ${MEDIA}/damaged_h263.avi)
odom_refuses("a truncated avi" "error: '.*truncated.avi' ended after [0-9]+ of its 20 frames" ${MEDIA}/truncated.avi)
odom_refuses("an HEVC video" "error: '.*hevc.mkv': its video codec 'hevc' cannot export motion vectors" ${MEDIA}/hevc.mkv)
odom_refuses("an MJPEG video" "codec 'mjpeg' cannot export motion vectors" ${MEDIA}/mjpeg.avi)
odom_refuses("a malformed log" "bad.csv:2: column 'motion_x'" ${MEDIA}/bad.csv)
odom_refuses("no input" "INPUT is required")
odom_refuses("an unknown flag" "--bogus" ${MEDIA}/good.mp4 --bogus)

add_test(NAME "tools: mvnav-odom exit codes"
         COMMAND ${CMAKE_COMMAND} -DODOM=${ODOM} -DMEDIA=${MEDIA} -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_codes.cmake)
set_tests_properties("tools: mvnav-odom exit codes" PROPERTIES FIXTURES_REQUIRED tool_media)

# Setup files and flags: the thesis rig's file loads; bad setups are refused naming the flag.
add_test(NAME "tools: mvnav-odom loads the thesis rig setup file"
         COMMAND ${ODOM} --config ${PROJECT_SOURCE_DIR}/examples/setups/thesis_rig.toml ${MEDIA}/good.mp4 -o ${MEDIA}/rig.csv)
set_tests_properties("tools: mvnav-odom loads the thesis rig setup file" PROPERTIES FIXTURES_REQUIRED tool_media)
# A bad setup file: exit 2 and a message naming the file, the line and what was expected
# (never CLI11's "INI was not able to parse").
# `regex` follows "--config 'FILE': " unless it starts with "--" itself.
function(odom_bad_setup name content regex)
  string(MAKE_C_IDENTIFIER "${name}" stem)
  string(FIND "${regex}" "--" at)
  if(NOT at EQUAL 0)
    set(regex "--config '[^']*/${stem}\\.toml': ${regex}")
  endif()
  file(WRITE ${MVNAV_TOOL_TMP}/${stem}.toml "${content}")
  add_test(NAME "tools: mvnav-odom refuses a setup file with ${name}"
           COMMAND ${CMAKE_COMMAND} -DCLIFF=${ODOM} -DRC=2 "-DREGEX=mvnav-odom: error: ${regex}"
                   "-DARGS=--config|${MVNAV_TOOL_TMP}/${stem}.toml|${MEDIA}/good.mp4|-o|${MVNAV_TOOL_TMP}/${stem}.csv"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_message.cmake)
  set_tests_properties("tools: mvnav-odom refuses a setup file with ${name}" PROPERTIES FIXTURES_REQUIRED tool_media
    FAIL_REGULAR_EXPRESSION "INI was not able")
endfunction()
odom_bad_setup("a misspelt key" "height-cn = 31\n"
  "--config '[^']*a_misspelt_key.toml': line 1: unknown key 'height-cn': .*did you mean 'height-cm'")
odom_bad_setup("a line without '='" "# the rig\nheight-cm 31\n"
  "--config '[^']*\\.toml': line 2: 'height-cm 31': expected key = value TOML")
odom_bad_setup("a section" "[camera]\nheight-cm = 31\n" "line 1: '\\[camera\\]': sections are not used")
odom_bad_setup("an unquoted value with a blank" "method = \"thesis\"\nheight-cm = 31 cm\n"
  "line 2: 'height-cm = 31 cm': expected key = value TOML")
odom_bad_setup("an unconvertible value" "height-cm = \"abc\"\n" "line 1: height-cm = \"abc\": Could not convert")
odom_bad_setup("a value the tool refuses" "\nheight-cm = -5\n"
  "--height-cm -5: expected a positive height in cm \\(set by --config '[^']*a_value_the_tool_refuses.toml' line 2\\)")
odom_bad_setup("a key set twice" "height-cm = 31\n\nheight-cm = 32\n" "line 3: 'height-cm' is set again \\(first on line 1\\)")
odom_bad_setup("an unclosed string" "method = \"thesis\n" "line 1: 'method = \"thesis': expected key = value TOML")
odom_bad_setup("an unclosed array" "height-cm = [31,\n32\n" "line 1: 'height-cm = \\[31, 32': expected key = value TOML")
odom_bad_setup("a flag that cannot be set there" "config = \"other.toml\"\n" "line 1: 'config' cannot be set in a setup file")
add_test(NAME "tools: mvnav-odom refuses a missing setup file"
         COMMAND ${CMAKE_COMMAND} -DCLIFF=${ODOM} -DRC=2
                 "-DREGEX=mvnav-odom: error: --config '[^']*no_such.toml': cannot read the setup file"
                 "-DARGS=--config|${MVNAV_TOOL_TMP}/no_such.toml|${MEDIA}/good.mp4"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_exit_message.cmake)
set_tests_properties("tools: mvnav-odom refuses a missing setup file" PROPERTIES FIXTURES_REQUIRED tool_media)
# The command line wins over the file, so the file's bad value is never read.
add_test(NAME "tools: mvnav-odom --height-cm overrides the setup file"
         COMMAND ${ODOM} --config ${MVNAV_TOOL_TMP}/an_unconvertible_value.toml --height-cm 31 ${MEDIA}/good.mp4
                 -o ${MVNAV_TOOL_TMP}/override.csv)
set_tests_properties("tools: mvnav-odom --height-cm overrides the setup file" PROPERTIES FIXTURES_REQUIRED tool_media
  PASS_REGULAR_EXPRESSION "frames \\(mpeg4 video 160x128\\)")
odom_refuses("a negative height" "--height-cm -5: expected a positive height" ${MEDIA}/good.mp4 --height-cm -5)
odom_refuses("a zero view angle" "--hfov-deg 0: expected a view angle in \\(0, 180\\)" ${MEDIA}/good.mp4 --hfov-deg 0)
odom_refuses("a 180 degree view angle" "--vfov-deg 180" ${MEDIA}/good.mp4 --vfov-deg 180)
# A camera looking (nearly) straight down is fine for the planar method; the thesis' classifier needs one looking ahead.
odom_refuses("an axis above the horizon" "behind the camera|horizon" ${MEDIA}/good.mp4 --axis-distance-cm 3 --method thesis)
odom_refuses("an unknown method" "--method: .*planarx" ${MEDIA}/good.mp4 --method planarx)
odom_refuses("an unknown format" "--format" ${MEDIA}/good.mp4 --format xml)
file(WRITE ${MVNAV_TOOL_TMP}/truncated_line.csv
  "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,frame_w,frame_h\n0,0,I,,,,,,,,,,,320,240\n1,0.1,P,-1,16,16,8,8,0,-4\n")
odom_refuses("a log with a truncated line" "truncated_line.csv:3: expected 15 comma-separated columns, got 10"
             ${MVNAV_TOOL_TMP}/truncated_line.csv)
# A log's frame size or times that libmvnav cannot use: bad input (exit 3, check_exit_codes.cmake).
set(log_header "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,frame_w,frame_h")
file(WRITE ${MEDIA}/huge_frame.csv "${log_header}\n0,0,I,,,,,,,,,,,65535,65535\n1,0.1,P,-1,16,16,8,8,4,0,4,9,8,65535,65535\n")
file(WRITE ${MEDIA}/tiny_frame.csv "${log_header}\n0,0,I,,,,,,,,,,,1,1\n1,0.1,P,-1,16,16,8,8,4,0,4,9,8,1,1\n")
file(WRITE ${MEDIA}/negative_time.csv "${log_header}\n0,-0.5,I,,,,,,,,,,,320,240\n")
file(WRITE ${MEDIA}/backwards_time.csv
  "${log_header}\n0,0,I,,,,,,,,,,,320,240\n1,0.2,P,-1,16,16,8,8,4,0,4,9,8,320,240\n2,0.1,P,-1,16,16,8,8,4,0,4,9,8,320,240\n")
odom_refuses("a log with a 65535x65535 frame" "huge_frame.csv:2: column 'frame_w': expected an integer in \\[16, 8192\\], got '65535'"
             ${MEDIA}/huge_frame.csv)
odom_refuses("a log with a 1x1 frame" "tiny_frame.csv:2: column 'frame_w': expected an integer in \\[16, 8192\\], got '1'"
             ${MEDIA}/tiny_frame.csv)
odom_refuses("a log with a negative time" "negative_time.csv:2: column 'time_s': expected a time >= 0 s, got '-0.5'"
             ${MEDIA}/negative_time.csv)
odom_refuses("a log whose time goes backwards"
             "backwards_time.csv:4: column 'time_s': expected a time >= the previous frame's 0.2 s .*, got '0.1'"
             ${MEDIA}/backwards_time.csv)
add_test(NAME "tools: mvnav-odom --format tum"
         COMMAND ${ODOM} ${MEDIA}/good.mp4 --format tum)
set_tests_properties("tools: mvnav-odom --format tum" PROPERTIES FIXTURES_REQUIRED tool_media
  PASS_REGULAR_EXPRESSION "# timestamp tx ty tz qx qy qz qw.*\n0\\.000000 0\\.000000 0\\.000000 0 0 0 0\\.000000000 1\\.000000000")
odom_refuses("a frame too small for the evaluated area" "evaluated area .* fewer than min_vectors"
             ${MEDIA}/good.mp4 --eval-top-fraction 0.95)
odom_refuses("a frame too small for the thesis' evaluated area" "evaluated area .* fewer than min_valid_blocks"
             ${MEDIA}/good.mp4 --eval-top-fraction 0.9 --method thesis)

# The README sample: the simulated 100 cm are reported within 1 %, and --calibrate prints
# the bias that would have made the run exact.
foreach(method "" thesis)
  add_test(NAME "tools: mvnav-odom measures the README sample within 1 % (method: ${method})"
           COMMAND ${CMAKE_COMMAND} -DODOM=${ODOM} -DSAMPLE=${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4
                   -DTRUTH=${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick_truth.csv -DMETHOD=${method}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_sample.cmake)
endforeach()
add_test(NAME "tools: mvnav-odom --calibrate-distance-cm"
         COMMAND ${ODOM} ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4 -o ${MVNAV_TOOL_TMP}/cal.csv
                 --method thesis --calibrate-distance-cm 100)
set_tests_properties("tools: mvnav-odom --calibrate-distance-cm" PROPERTIES
  PASS_REGULAR_EXPRESSION "true 100.00 cm -> --fw-bias = 1\\.00[0-9]+")
odom_refuses("a calibration of the wrong sign" "--calibrate-distance-cm -100"
             ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4 -o ${MVNAV_TOOL_TMP}/cal2.csv
             --method thesis --calibrate-distance-cm -100)

# The planar method (the default) on the sample: the summary line, 77 frames, within 1 %.
add_test(NAME "tools: mvnav-odom --method planar on the sample"
         COMMAND ${ODOM} ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4 --method planar -o ${MVNAV_TOOL_TMP}/planar.csv)
set_tests_properties("tools: mvnav-odom --method planar on the sample" PROPERTIES
  PASS_REGULAR_EXPRESSION "77 frames .*distance (99|100)\\.[0-9]+ cm")
odom_refuses("--calibrate with the planar method" "applies to --method thesis"
             ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4 --method planar -o ${MVNAV_TOOL_TMP}/planar2.csv
             --calibrate-distance-cm 100)

# -o and --dump-mvs onto a FIFO, a character device and symlinks: each stays what it was and
# gets the rows (scripts/output_targets.sh; as root it runs again as nobody).
add_test(NAME "tools: mvnav-odom writes FIFOs, devices and symlinks in place"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/output_targets.sh ${ODOM}
                 ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4 ${MVNAV_TOOL_TMP}/output_targets --as-nobody)
set_tests_properties("tools: mvnav-odom writes FIFOs, devices and symlinks in place" PROPERTIES
  TIMEOUT 300 PASS_REGULAR_EXPRESSION "(^|\n)OK\n" FAIL_REGULAR_EXPRESSION "FAIL")

# Batch: several inputs, --jobs, --output-dir, the summary (issue 21).
add_test(NAME "tools: mvnav-odom batch over several recordings"
         COMMAND ${CMAKE_COMMAND} -DODOM=${ODOM} -DSAMPLE=${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4
                 -DTRUTH=${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick_truth.csv -DWORK=${MVNAV_TOOL_TMP}/batch
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_batch.cmake)
