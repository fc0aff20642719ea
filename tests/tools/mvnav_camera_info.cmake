# --camera-info: mvnav-sim renders through a calibrated lens and mvnav-odom, given the same
# file, measures the run; a file for another frame size, or a bad file, is refused naming
# the file (and the field).
#
# This file is two things. Included by tests/tools/CMakeLists.txt it adds the tests. Run as
# a script (cmake -DTOOL=exe -DARGS=a|b|c [-DDISTANCE_CM=d] -P mvnav_camera_info.cmake) it
# runs mvnav-odom once and checks that the summary's distance is within 2 % of DISTANCE_CM.
if(CMAKE_SCRIPT_MODE_FILE)
  string(REPLACE "|" ";" args "${ARGS}")
  execute_process(COMMAND ${TOOL} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${TOOL} ${args}: exit code ${rc}\n${out}${err}")
  endif()
  if(NOT "${out}${err}" MATCHES "frames \\(mpeg4 video 320x240\\), distance ([0-9]+)\\.([0-9][0-9]) cm")
    message(FATAL_ERROR "${TOOL} ${args}: no summary line with the distance:\n${out}${err}")
  endif()
  # Hundredths of a cm, integer maths: within 2 %.
  math(EXPR got "${CMAKE_MATCH_1} * 100 + ${CMAKE_MATCH_2}")
  math(EXPR lo "${DISTANCE_CM} * 98")
  math(EXPR hi "${DISTANCE_CM} * 102")
  if(got LESS lo OR got GREATER hi)
    message(FATAL_ERROR "distance ${CMAKE_MATCH_1}.${CMAKE_MATCH_2} cm, expected ${DISTANCE_CM} cm within 2 %")
  endif()
  message(STATUS "distance ${CMAKE_MATCH_1}.${CMAKE_MATCH_2} cm (truth ${DISTANCE_CM} cm)")
  return()
endif()

set(CI_DATA ${MVNAV_TESTDATA_DIR}/camera_info)
set(CI_TMP ${MVNAV_TOOL_TMP}/camera_info)
file(MAKE_DIRECTORY ${CI_TMP})
set(CI_LENS ${CI_DATA}/ros_plumb_bob_320x240.yaml)
set(CI_CLIP ${CI_TMP}/ros_plumb_bob_40cm.mp4)
set(CI_CHECK ${PROJECT_SOURCE_DIR}/tests/tools/scripts/check_exit_message.cmake)

# ci_refuses(name tool rc regex args...): exit code `rc` and `regex` on stderr (after the
# rendered clip when the arguments name it).
function(ci_refuses name tool rc regex)
  string(REPLACE ";" "|" joined "${ARGN}")
  add_test(NAME "tools: camera-info: ${name}"
           COMMAND ${CMAKE_COMMAND} -DCLIFF=$<TARGET_FILE:${tool}> -DRC=${rc} "-DREGEX=${regex}" "-DARGS=${joined}"
                   -P ${CI_CHECK})
  if("${ARGN}" MATCHES "ros_plumb_bob_40cm")
    set_tests_properties("tools: camera-info: ${name}" PROPERTIES FIXTURES_REQUIRED camera_info_clip)
  endif()
endfunction()

if(TARGET mvnav-sim)
  # 20 cm/s for 2 s: 40 cm, seen through the sample's plumb_bob lens.
  add_test(NAME "tools: camera-info: mvnav-sim renders through a ROS plumb_bob lens"
           COMMAND $<TARGET_FILE:mvnav-sim> --camera-info ${CI_LENS} --segment 20,0,2 --fps 10
                   --surface-size-px 512 -q --output ${CI_CLIP})
  set_tests_properties("tools: camera-info: mvnav-sim renders through a ROS plumb_bob lens" PROPERTIES
    FIXTURES_SETUP camera_info_clip)
  add_test(NAME "tools: camera-info: mvnav-odom measures the 40 cm run within 2 %"
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:mvnav-odom> -DDISTANCE_CM=40
                   "-DARGS=--camera-info|${CI_LENS}|${CI_CLIP}|-o|${CI_TMP}/odom.csv" -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties("tools: camera-info: mvnav-odom measures the 40 cm run within 2 %" PROPERTIES
    FIXTURES_REQUIRED camera_info_clip)
  # The setup file's key is the long flag's name.
  file(WRITE ${CI_TMP}/lens.toml "height-cm = 31\ncamera-info = \"${CI_LENS}\"\n")
  add_test(NAME "tools: camera-info: mvnav-odom takes camera-info from a setup file"
           COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:mvnav-odom> -DDISTANCE_CM=40
                   "-DARGS=--config|${CI_TMP}/lens.toml|${CI_CLIP}|-o|${CI_TMP}/odom_config.csv"
                   -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties("tools: camera-info: mvnav-odom takes camera-info from a setup file" PROPERTIES
    FIXTURES_REQUIRED camera_info_clip)

  # A calibration for another frame size: usage error naming the file and both sizes.
  ci_refuses("mvnav-odom refuses a 640x480 calibration for a 320x240 video" mvnav-odom 2
    "mvnav-odom: error: --camera-info '[^']*opencv_plumb_bob_640x480.yaml' is calibrated for 640x480, the video is 320x240"
    --camera-info ${CI_DATA}/opencv_plumb_bob_640x480.yaml ${CI_CLIP} -o ${CI_TMP}/mismatch.csv)
  file(WRITE ${CI_TMP}/mismatch.toml "camera-info = \"${CI_DATA}/opencv_plumb_bob_640x480.yaml\"\n")
  ci_refuses("mvnav-odom names the setup file's line of a mismatched calibration" mvnav-odom 2
    "is calibrated for 640x480, the video is 320x240 \\(set by --config '[^']*mismatch.toml' line 1\\)"
    --config ${CI_TMP}/mismatch.toml ${CI_CLIP} -o ${CI_TMP}/mismatch2.csv)
  ci_refuses("mvnav-sim refuses a 640x480 calibration for its 320x240 frames" mvnav-sim 2
    "mvnav-sim: error: --camera-info '[^']*opencv_plumb_bob_640x480.yaml' is calibrated for 640x480, the video is 320x240"
    --camera-info ${CI_DATA}/opencv_plumb_bob_640x480.yaml --segment 20,0,1 --surface-size-px 256 -q)
endif()

# The lens replaces the view angles: both on the command line is a usage error.
ci_refuses("mvnav-odom refuses --camera-info with --hfov-deg" mvnav-odom 2 "excludes"
  --camera-info ${CI_LENS} --hfov-deg 40 ${CI_CLIP})
# Bad files: exit 3 (a malformed input) and the file and the field on stderr, before the
# video is opened; a lens that cannot be inverted over its frame is a usage error (2).
foreach(case
    "bad_missing_image_width.yaml|3|image_width: missing"
    "bad_camera_matrix_6_numbers.yaml|3|camera_matrix.data: expected 9 numbers \\(rows 3 x cols 3\\), got 6"
    "bad_skew.yaml|3|camera_matrix.data\\[1\\] \\(skew\\): expected 0, got 0.8"
    "bad_unknown_model.yaml|3|distortion_model: unknown model 'unified'"
    "bad_rational_polynomial.yaml|3|distortion_model: 'rational_polynomial' \\(k1..k6\\) is not supported"
    "bad_opencv_rational.yaml|3|distortion_coefficients.data: coefficient 6 of 8"
    "bad_non_numeric.yaml|3|camera_matrix.data\\[4\\]: expected a number, got 'n/a'"
    "bad_garbage.yaml|3|line 2: not YAML"
    "bad_distortion_too_strong.yaml|2|camera intrinsics: the distortion cannot be inverted"
    "no_such_file.yaml|3|cannot open: No such file")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 file)
  list(GET parts 1 rc)
  list(GET parts 2 regex)
  ci_refuses("mvnav-odom refuses ${file}" mvnav-odom ${rc}
    "mvnav-odom: error: --camera-info '[^']*${file}': ${regex}"
    --camera-info ${CI_DATA}/${file} ${CI_TMP}/never_opened.mp4)
endforeach()
