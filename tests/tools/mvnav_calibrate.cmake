# mvnav-calibrate: a misaligned mount recovered from simulated drives, odometry with the
# setup file it writes, and refusal of drives that cannot determine the mount.
#
# This file is two things. Included by tests/tools/CMakeLists.txt it adds the tests. Run as a
# script (cmake -DMODE=... -P mvnav_calibrate.cmake) it runs one check:
#   MODE=mount  -DTOOL=exe -DARGS=a|b -DOUT=setup.toml -DEXPECT=key=value|... -DTOL=key=value|...
#               [-DHAS=regex] [-DLACKS=regex]
#               calibrates, then checks each key of the written setup file within its tolerance
#               (and that the file matches HAS and does not match LACKS);
#   MODE=odom   -DTOOL=mvnav-odom -DARGS=a|b -DTRUTH=truth.csv -DPATH_CM=n -DSHARE_PERMILLE=n -DYAW_TOL_DEG=x
#               runs mvnav-odom, checks its end pose against the truth CSV's last row: the
#               position within SHARE_PERMILLE/1000 of the path, the heading within YAW_TOL_DEG;
#   MODE=refuse -DTOOL=exe -DARGS=a|b -DRC=n -DREGEX=re [-DABSENT=file]
#               checks the exit code and the message, and that ABSENT was not written.
# CMake's arithmetic is integer: values are compared in thousandths.
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_minimum_required(VERSION 3.20)
  # "12.3456" -> 12345 (thousandths, truncated toward zero).
  function(thousandths text out)
    if(NOT "${text}" MATCHES "^(-?)([0-9]+)(\\.([0-9]*))?$")
      message(FATAL_ERROR "not a number: '${text}'")
    endif()
    set(sign "${CMAKE_MATCH_1}")
    set(whole "${CMAKE_MATCH_2}")
    string(SUBSTRING "${CMAKE_MATCH_4}000" 0 3 frac)
    math(EXPR v "${whole} * 1000 + ${frac}")
    if(sign)
      math(EXPR v "-${v}")
    endif()
    set(${out} ${v} PARENT_SCOPE)
  endfunction()
  function(abs_value v out)
    if(v LESS 0)
      math(EXPR v "-(${v})")
    endif()
    set(${out} ${v} PARENT_SCOPE)
  endfunction()

  string(REPLACE "|" ";" args "${ARGS}")
  if(ABSENT)
    file(REMOVE ${ABSENT})
  endif()
  execute_process(COMMAND ${TOOL} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(all "${out}${err}")
  if(all MATCHES "internal error|Segmentation|Aborted|terminate called")
    message(FATAL_ERROR "${TOOL} ${args}: crashed or internal error:\n${all}")
  endif()
  if(MODE STREQUAL "refuse")
    if(NOT rc EQUAL RC)
      message(FATAL_ERROR "${TOOL} ${args}: exit code ${rc}, expected ${RC}\n${all}")
    endif()
    if(NOT err MATCHES "${REGEX}")
      message(FATAL_ERROR "${TOOL} ${args}: stderr does not match '${REGEX}':\n${err}")
    endif()
    if(ABSENT AND (EXISTS ${ABSENT} OR EXISTS ${ABSENT}.part))
      message(FATAL_ERROR "${TOOL} ${args}: left '${ABSENT}' behind")
    endif()
    return()
  endif()
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${TOOL} ${args}: exit code ${rc}\n${all}")
  endif()
  message(STATUS "${err}")
  if(MODE STREQUAL "mount")
    file(READ ${OUT} setup)
    message(STATUS "${OUT}:\n${setup}")
    if(HAS AND NOT setup MATCHES "${HAS}")
      message(FATAL_ERROR "${OUT} does not match '${HAS}'")
    endif()
    if(LACKS AND setup MATCHES "${LACKS}")
      message(FATAL_ERROR "${OUT} matches '${LACKS}'")
    endif()
    string(REPLACE "|" ";" expect "${EXPECT}")
    string(REPLACE "|" ";" tolerances "${TOL}")
    foreach(pair IN LISTS expect)
      string(REPLACE "=" ";" kv "${pair}")
      list(GET kv 0 key)
      list(GET kv 1 want)
      foreach(t IN LISTS tolerances)
        if(t MATCHES "^${key}=(.*)$")
          set(tol "${CMAKE_MATCH_1}")
        endif()
      endforeach()
      if(NOT setup MATCHES "\n${key} = (-?[0-9.]+)\n")
        message(FATAL_ERROR "${OUT} has no line '${key} = NUMBER'")
      endif()
      set(got "${CMAKE_MATCH_1}")
      thousandths("${got}" g)
      thousandths("${want}" w)
      thousandths("${tol}" tl)
      math(EXPR d "${g} - ${w}")
      abs_value(${d} d)
      if(d GREATER tl)
        message(FATAL_ERROR "${key} = ${got}, truth ${want}: off by more than ${tol}")
      endif()
    endforeach()
  elseif(MODE STREQUAL "odom")
    if(NOT err MATCHES "end pose x (-?[0-9.]+) cm y (-?[0-9.]+) cm yaw (-?[0-9.]+) deg")
      message(FATAL_ERROR "no end pose in mvnav-odom's summary:\n${err}")
    endif()
    foreach(i 1 2 3)
      thousandths("${CMAKE_MATCH_${i}}" m${i})
    endforeach()
    file(STRINGS ${TRUTH} lines)
    list(GET lines -1 last)
    string(REPLACE "," ";" cols "${last}")
    list(GET cols 2 tx)
    list(GET cols 3 ty)
    list(GET cols 4 tyaw)
    thousandths("${tx}" t1)
    thousandths("${ty}" t2)
    thousandths("${tyaw}" t3)
    # Position error, squared, in (thousandths of a cm)^2, against (share x path)^2.
    math(EXPR dx "${m1} - ${t1}")
    math(EXPR dy "${m2} - ${t2}")
    math(EXPR e2 "${dx} * ${dx} + ${dy} * ${dy}")
    math(EXPR lim "${PATH_CM} * ${SHARE_PERMILLE}")
    math(EXPR lim2 "${lim} * ${lim}")
    # Heading error wrapped to [-180, 180) degrees (the summary wraps, the truth does not).
    math(EXPR dyaw "((${m3} - ${t3}) % 360000 + 540000) % 360000 - 180000")
    abs_value(${dyaw} dyaw)
    thousandths("${YAW_TOL_DEG}" yaw_tol)
    message(STATUS "end pose error: ${dx} ${dy} (1/1000 cm), heading ${dyaw} (1/1000 deg); truth ${tx} ${ty} ${tyaw}")
    if(e2 GREATER lim2)
      message(FATAL_ERROR "end point off by more than ${SHARE_PERMILLE}/1000 of the ${PATH_CM} cm path: "
                          "dx ${dx}, dy ${dy} thousandths of a cm")
    endif()
    if(dyaw GREATER yaw_tol)
      message(FATAL_ERROR "end heading off by ${dyaw} thousandths of a degree (at most ${YAW_TOL_DEG} deg)")
    endif()
  endif()
  return()
endif()

set(CALIBRATE $<TARGET_FILE:mvnav-calibrate>)
set(CAL_TMP ${MVNAV_TOOL_TMP}/calibrate)
file(MAKE_DIRECTORY ${CAL_TMP})
set(CAL_SCRIPT ${CMAKE_CURRENT_LIST_FILE})

add_test(NAME "tools: mvnav-calibrate --help" COMMAND ${CALIBRATE} --help)
set_tests_properties("tools: mvnav-calibrate --help" PROPERTIES
  PASS_REGULAR_EXPRESSION "--straight.*--distance-cm.*--turn.*--height-cm")
add_test(NAME "tools: mvnav-calibrate --version" COMMAND ${CALIBRATE} --version)
set_tests_properties("tools: mvnav-calibrate --version" PROPERTIES PASS_REGULAR_EXPRESSION "${PROJECT_VERSION}")

# cal_refuses(name rc regex fixtures ARGS...): the exit code, the reason, no setup file left.
function(cal_refuses name rc regex fixtures)
  add_test(NAME "tools: mvnav-calibrate refuses ${name}"
           COMMAND ${CMAKE_COMMAND} -DMODE=refuse -DTOOL=${CALIBRATE} -DRC=${rc} "-DREGEX=${regex}"
                   -DABSENT=${CAL_TMP}/never.toml "-DARGS=${ARGN}|-o|${CAL_TMP}/never.toml" -P ${CAL_SCRIPT})
  if(fixtures)
    set_tests_properties("tools: mvnav-calibrate refuses ${name}" PROPERTIES FIXTURES_REQUIRED "${fixtures}")
  endif()
endfunction()
# Bad command lines and files: exit 2 (usage) or 3 (input), a message naming the flag or file.
cal_refuses("a missing --distance-cm" 2 "--distance-cm is required" "" "--straight|${CAL_TMP}/nope.mp4")
cal_refuses("a zero distance" 2 "--distance-cm: Value 0 not in range" "" "--straight|${CAL_TMP}/nope.mp4|--distance-cm|0")
cal_refuses("a missing file" 3 "mvnav-calibrate: error: cannot open '.*nope.mp4'" ""
  "--straight|${CAL_TMP}/nope.mp4|--distance-cm|100")

if(TARGET mvnav-sim)
  # The mount as it really is: 2 deg yaw, 1.5 deg roll, 3 cm left, 2 cm higher than the
  # nominal rig, the axis meeting the floor at 95 cm instead of 100 (pitch 19.156 deg, not 17.223).
  file(WRITE ${CAL_TMP}/true_mount.toml
    "yaw-deg = 2\nroll-deg = 1.5\nlateral-offset-cm = 3\nheight-cm = 33\naxis-distance-cm = 95\n")
  set(CAL_SIM $<TARGET_FILE:mvnav-sim> --config ${CAL_TMP}/true_mount.toml --fps 10 --surface-size-px 1024 -q)
  # cal_render(name fixture segments...): a drive filmed by the true mount, and its truth.
  function(cal_render name)
    set(segments)
    foreach(s ${ARGN})
      list(APPEND segments --segment ${s})
    endforeach()
    add_test(NAME "tools: mvnav-calibrate renders the ${name} drive"
             COMMAND ${CAL_SIM} ${segments} -o ${CAL_TMP}/${name}.mp4 --truth ${CAL_TMP}/${name}.csv)
    set_tests_properties("tools: mvnav-calibrate renders the ${name} drive" PROPERTIES FIXTURES_SETUP cal_${name})
  endfunction()
  cal_render(straight 20,0,5)        # 1 m
  cal_render(turn 0,30,6)            # 180 deg in place
  cal_render(curved 20,10,5)         # 1 m turning 50 deg: not straight
  cal_render(turn_driving 0,30,3 10,30,3)  # half the turn in place, half on an arc
  cal_render(lpath 20,0,5 0,30,3 20,0,5)
  cal_render(square 20,0,5 0,30,3 20,0,5 0,30,3 20,0,5 0,30,3 20,0,5 0,30,3)

  # From the nominal setup (the defaults) to the true mount: within 0.2 deg and 3 mm.
  add_test(NAME "tools: mvnav-calibrate recovers a misaligned mount"
           COMMAND ${CMAKE_COMMAND} -DMODE=mount -DTOOL=${CALIBRATE}
                   "-DARGS=--straight|${CAL_TMP}/straight.mp4|--distance-cm|100|--turn|${CAL_TMP}/turn.mp4|-o|${CAL_TMP}/calibrated.toml"
                   -DOUT=${CAL_TMP}/calibrated.toml
                   "-DEXPECT=height-cm=33|pitch-deg=19.156|roll-deg=1.5|yaw-deg=2|offset-cm=34|lateral-offset-cm=3"
                   "-DTOL=height-cm=0.3|pitch-deg=0.2|roll-deg=0.2|yaw-deg=0.2|offset-cm=0.3|lateral-offset-cm=0.3"
                   -P ${CAL_SCRIPT})
  set_tests_properties("tools: mvnav-calibrate recovers a misaligned mount" PROPERTIES
    FIXTURES_REQUIRED "cal_straight;cal_turn" FIXTURES_SETUP cal_setup
    PASS_REGULAR_EXPRESSION "height [0-9.]+ ± [0-9.]+ cm, pitch [0-9.]+ ± [0-9.]+ deg, roll .*residual [0-9.]+ px RMS")

  # Through a calibrated lens (plumb_bob, 60 deg wide): the file names the lens, not view angles
  # (--camera-info excludes them).
  set(CAL_LENS ${MVNAV_TESTDATA_DIR}/camera_info/ros_plumb_bob_320x240.yaml)
  foreach(drive straight:20,0,5 turn:0,30,6)
    string(REPLACE ":" ";" dp ${drive})
    list(GET dp 0 name)
    list(GET dp 1 segment)
    add_test(NAME "tools: mvnav-calibrate renders the ${name} drive through a lens"
             COMMAND ${CAL_SIM} --camera-info ${CAL_LENS} --segment ${segment} -o ${CAL_TMP}/lens_${name}.mp4)
    set_tests_properties("tools: mvnav-calibrate renders the ${name} drive through a lens" PROPERTIES
      FIXTURES_SETUP cal_lens_${name})
  endforeach()
  add_test(NAME "tools: mvnav-calibrate recovers a misaligned mount through a calibrated lens"
           COMMAND ${CMAKE_COMMAND} -DMODE=mount -DTOOL=${CALIBRATE}
                   "-DARGS=--camera-info|${CAL_LENS}|--straight|${CAL_TMP}/lens_straight.mp4|--distance-cm|100|--turn|${CAL_TMP}/lens_turn.mp4|-o|${CAL_TMP}/lens.toml"
                   -DOUT=${CAL_TMP}/lens.toml
                   "-DEXPECT=height-cm=33|pitch-deg=19.156|roll-deg=1.5|yaw-deg=2|offset-cm=34|lateral-offset-cm=3"
                   "-DTOL=height-cm=0.3|pitch-deg=0.2|roll-deg=0.2|yaw-deg=0.2|offset-cm=0.3|lateral-offset-cm=0.3"
                   "-DHAS=\ncamera-info = '[^']*/ros_plumb_bob_320x240.yaml'\n" "-DLACKS=fov-deg" -P ${CAL_SCRIPT})
  set_tests_properties("tools: mvnav-calibrate recovers a misaligned mount through a calibrated lens" PROPERTIES
    FIXTURES_REQUIRED "cal_lens_straight;cal_lens_turn")

  # The setup file it wrote, read by mvnav-odom: the true mount's drives end within 0.5 % of
  # the path and 0.3 deg of heading.
  foreach(drive lpath:200 square:400)
    string(REPLACE ":" ";" dp ${drive})
    list(GET dp 0 name)
    list(GET dp 1 path_cm)
    add_test(NAME "tools: mvnav-odom with the calibrated setup ends the ${name} within 0.5 %"
             COMMAND ${CMAKE_COMMAND} -DMODE=odom -DTOOL=$<TARGET_FILE:mvnav-odom>
                     "-DARGS=${CAL_TMP}/${name}.mp4|--config|${CAL_TMP}/calibrated.toml|-o|${CAL_TMP}/${name}_odom.csv"
                     -DTRUTH=${CAL_TMP}/${name}.csv -DPATH_CM=${path_cm} -DSHARE_PERMILLE=5 -DYAW_TOL_DEG=0.3
                     -P ${CAL_SCRIPT})
    set_tests_properties("tools: mvnav-odom with the calibrated setup ends the ${name} within 0.5 %" PROPERTIES
      FIXTURES_REQUIRED "cal_setup;cal_${name}")
  endforeach()
  # ... and the simulator reads it too.
  add_test(NAME "tools: mvnav-calibrate's setup file is read by mvnav-sim"
           COMMAND $<TARGET_FILE:mvnav-sim> --config ${CAL_TMP}/calibrated.toml --size 160x120 --surface-size-px 256
                   --segment 10,0,0.2 --truth -)
  set_tests_properties("tools: mvnav-calibrate's setup file is read by mvnav-sim" PROPERTIES
    FIXTURES_REQUIRED cal_setup PASS_REGULAR_EXPRESSION "frame,time_s,x_cm")

  # Without a turn: the mount alone; the offsets are the starting setup's, and the file says so.
  add_test(NAME "tools: mvnav-calibrate without a turn keeps the offsets"
           COMMAND ${CALIBRATE} --straight ${CAL_TMP}/straight.mp4 --distance-cm 100 -o -)
  set_tests_properties("tools: mvnav-calibrate without a turn keeps the offsets" PROPERTIES
    FIXTURES_REQUIRED cal_straight
    PASS_REGULAR_EXPRESSION "No turn given.*\nheight-cm = 3[23]\\.[0-9]+\n.*\noffset-cm = 34\\.0000\nlateral-offset-cm = 0\\.0000\n")

  cal_refuses("a curved straight drive" 3
    "mvnav-calibrate: error: '.*curved.mp4': cannot calibrate the mount from this drive: not a straight drive: the heading changed by [0-9.]+ deg"
    cal_curved "--straight|${CAL_TMP}/curved.mp4|--distance-cm|100")
  cal_refuses("a straight drive as the turn" 3
    "error: '.*straight.mp4': cannot find the rotation centre from this turn: the turn measured -?[0-9.]+ deg; at least 30.0"
    cal_straight "--straight|${CAL_TMP}/straight.mp4|--distance-cm|100|--turn|${CAL_TMP}/straight.mp4")
  cal_refuses("a turn that drives half the time" 3
    "error: '.*turn_driving.mp4': cannot find the rotation centre from this turn: not a turn in place: the rotation centre moved [0-9.]+ cm"
    "cal_straight;cal_turn_driving"
    "--straight|${CAL_TMP}/straight.mp4|--distance-cm|100|--turn|${CAL_TMP}/turn_driving.mp4")
  cal_refuses("a distance too short to calibrate" 3 "cannot calibrate the mount from this drive: a straight drive of 10.0 cm is too short"
    cal_straight "--straight|${CAL_TMP}/straight.mp4|--distance-cm|10")
endif()

