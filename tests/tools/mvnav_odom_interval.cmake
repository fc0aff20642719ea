# mvnav-odom --reference-interval (a slow robot measured over longer steps) and the search
# range (--me-range-px: the warning, and auto raising the range), on mvnav-sim clips with
# their exact truth.
#
# This file is two things. Included by tests/tools/CMakeLists.txt it adds the tests. Run as a
# script (cmake -DODOM=... -DCLIP=... -DTRUTH=... -DCHECK=slow|range -P this file) it runs
# mvnav-odom twice on CLIP and checks both distances against the truth's last x_cm (straight
# runs), printing them.
if(CMAKE_SCRIPT_MODE_FILE)
  # Distance of a summary line, in hundredths of a cm (the summary prints 2 decimals).
  function(run_odom out_cm out_text)
    string(REPLACE "|" ";" args "${ARGN}")
    execute_process(COMMAND ${ODOM} ${CLIP} -o ${CLIP}.csv ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                    ERROR_VARIABLE err)
    if(NOT rc EQUAL 0 OR err MATCHES "internal error|Segmentation|Aborted|terminate called")
      message(FATAL_ERROR "mvnav-odom ${CLIP} ${args}: exit code ${rc}\n${out}${err}")
    endif()
    if(NOT err MATCHES "distance (-?[0-9]+)\\.([0-9][0-9]) cm")
      message(FATAL_ERROR "mvnav-odom ${CLIP} ${args}: no distance in its summary:\n${err}")
    endif()
    set(${out_cm} "${CMAKE_MATCH_1}${CMAKE_MATCH_2}" PARENT_SCOPE)
    set(${out_text} "${err}" PARENT_SCOPE)
  endfunction()
  # |value - truth| in hundredths of the truth's per cent (value, truth in hundredths of a cm).
  function(error_permyriad value truth out)
    math(EXPR d "${value} - ${truth}")
    if(d LESS 0)
      math(EXPR d "-${d}")
    endif()
    math(EXPR e "${d} * 10000 / ${truth}")
    set(${out} ${e} PARENT_SCOPE)
  endfunction()
  function(pct permyriad out)
    math(EXPR i "${permyriad} / 100")
    math(EXPR f "${permyriad} % 100")
    if(f LESS 10)
      set(f "0${f}")
    endif()
    set(${out} "${i}.${f} %" PARENT_SCOPE)
  endfunction()

  file(STRINGS ${TRUTH} truth_lines)
  list(GET truth_lines -1 truth_last)
  string(REPLACE "," ";" tcols "${truth_last}")
  list(GET tcols 2 truth_x_cm)
  string(REGEX MATCH "^([0-9]+)\\.([0-9][0-9])" m "${truth_x_cm}")
  set(truth "${CMAKE_MATCH_1}${CMAKE_MATCH_2}")
  math(EXPR truth "${truth}")  # strip leading zeros

  if(CHECK STREQUAL "slow")
    foreach(method planar thesis)
      run_odom(one one_text --method|${method}|--reference-interval|1)
      run_odom(auto auto_text --method|${method}|--reference-interval|auto)
      error_permyriad(${one} ${truth} e_one)
      error_permyriad(${auto} ${truth} e_auto)
      pct(${e_one} p_one)
      pct(${e_auto} p_auto)
      string(REGEX MATCH "mean reference interval [0-9.]+ frames" mean "${auto_text}")
      message(STATUS "slow clip, ${method}, truth ${truth_x_cm} cm: interval 1 error ${p_one}, auto error ${p_auto} "
                     "(${mean})")
      if(e_auto GREATER 100)
        message(FATAL_ERROR "${method} --reference-interval auto: error ${p_auto} of the truth ${truth_x_cm} cm "
                            "(> 1 %)\n${auto_text}")
      endif()
      if(method STREQUAL "planar")
        # The default measures slow frames over several (LongBaseline): within 1 %; every frame
        # against the previous one alone is not.
        run_odom(short short_text --method|planar|--reference-interval|1|--max-baseline|0)
        error_permyriad(${short} ${truth} e_short)
        pct(${e_short} p_short)
        message(STATUS "slow clip, planar, --max-baseline 0: error ${p_short}")
        if(e_one GREATER 100)
          message(FATAL_ERROR "planar --reference-interval 1: error ${p_one} of the truth ${truth_x_cm} cm (> 1 %)"
                              "\n${one_text}")
        endif()
        if(NOT e_short GREATER 100)
          message(FATAL_ERROR "planar --max-baseline 0: error ${p_short} (expected > 1 % on a clip this slow)"
                              "\n${short_text}")
        endif()
      elseif(NOT e_one GREATER 100)
        message(FATAL_ERROR "${method} --reference-interval 1: error ${p_one} (expected > 1 % on a clip this slow)"
                            "\n${one_text}")
      endif()
      if(NOT mean MATCHES "interval ([2-9]|[1-9][0-9])")
        message(FATAL_ERROR "${method}: auto did not lengthen the interval:\n${auto_text}")
      endif()
    endforeach()
  elseif(CHECK STREQUAL "range")
    # A re-encoder search range of 8 px on a clip whose vectors reach 20 px: FFmpeg codes the
    # blocks beyond it as intra, the rest are at the limit.
    foreach(method planar thesis)
      run_odom(fixed fixed_text --method|${method}|--me-range-px|8)
      run_odom(auto auto_text --method|${method}|--me-range-px|8|--reference-interval|auto)
      error_permyriad(${fixed} ${truth} e_fixed)
      error_permyriad(${auto} ${truth} e_auto)
      pct(${e_fixed} p_fixed)
      pct(${e_auto} p_auto)
      string(REGEX MATCH "search range [0-9]+ px \\(raised [0-9]+ times\\)" raised "${auto_text}")
      message(STATUS "fast clip, ${method}, truth ${truth_x_cm} cm: range 8 px error ${p_fixed}, auto error "
                     "${p_auto} (${raised})")
      if(NOT fixed_text MATCHES "warning: '[^']*${CLIP_NAME}': [0-9]+ of [0-9]+ steps \\([0-9]+ %\\) have their vectors near the encoder's search range \\(8 px\\).*higher frame rate")
        message(FATAL_ERROR "${method}: no search-range warning at 8 px:\n${fixed_text}")
      endif()
      if(auto_text MATCHES "warning")
        message(FATAL_ERROR "${method}: auto still warns:\n${auto_text}")
      endif()
      if(NOT raised MATCHES "raised [1-9]")
        message(FATAL_ERROR "${method}: auto did not raise the search range:\n${auto_text}")
      endif()
      if(e_auto GREATER 50 OR NOT e_auto LESS e_fixed)
        message(FATAL_ERROR "${method}: auto with a raised range: error ${p_auto}, expected <= 0.5 % and below the "
                            "8 px range's ${p_fixed}\n${auto_text}")
      endif()
    endforeach()
  else()
    message(FATAL_ERROR "CHECK must be slow or range, got '${CHECK}'")
  endif()
  return()
endif()

set(INTERVAL_TMP ${MVNAV_TOOL_TMP}/interval)
file(MAKE_DIRECTORY ${INTERVAL_TMP})
set(INTERVAL_SCRIPT ${CMAKE_CURRENT_LIST_FILE})

# 1 cm/s for 20 cm at 30 fps on carpet: 0.2 px per frame at the bottom of the image, where
# quarter-pel rounding swallows most of each step.
add_test(NAME "tools: mvnav-odom interval: make the slow clip"
         COMMAND $<TARGET_FILE:mvnav-sim> --segment 1,0,20 --fps 30 --surface carpet --still-before-s 0
                 --still-after-s 0 -q -o ${INTERVAL_TMP}/slow.mp4 --truth ${INTERVAL_TMP}/slow_truth.csv)
set_tests_properties("tools: mvnav-odom interval: make the slow clip" PROPERTIES FIXTURES_SETUP interval_slow)
add_test(NAME "tools: mvnav-odom by default and with --reference-interval auto measures 1 cm/s at 30 fps within 1 %"
         COMMAND ${CMAKE_COMMAND} -DODOM=$<TARGET_FILE:mvnav-odom> -DCLIP=${INTERVAL_TMP}/slow.mp4
                 -DTRUTH=${INTERVAL_TMP}/slow_truth.csv -DCHECK=slow -P ${INTERVAL_SCRIPT})
set_tests_properties("tools: mvnav-odom by default and with --reference-interval auto measures 1 cm/s at 30 fps within 1 %" PROPERTIES
  FIXTURES_REQUIRED interval_slow)

# 50 cm/s at 10 fps: vectors up to 20 px.
add_test(NAME "tools: mvnav-odom interval: make the fast clip"
         COMMAND $<TARGET_FILE:mvnav-sim> --segment 50,0,2 --fps 10 --still-before-s 0 --still-after-s 0 -q
                 -o ${INTERVAL_TMP}/fast.mp4 --truth ${INTERVAL_TMP}/fast_truth.csv
                 --mv-log ${INTERVAL_TMP}/fast_mvs.csv)
set_tests_properties("tools: mvnav-odom interval: make the fast clip" PROPERTIES FIXTURES_SETUP interval_fast)
add_test(NAME "tools: mvnav-odom warns near the search range and auto raises it"
         COMMAND ${CMAKE_COMMAND} -DODOM=$<TARGET_FILE:mvnav-odom> -DCLIP=${INTERVAL_TMP}/fast.mp4 -DCLIP_NAME=fast.mp4
                 -DTRUTH=${INTERVAL_TMP}/fast_truth.csv -DCHECK=range -P ${INTERVAL_SCRIPT})
set_tests_properties("tools: mvnav-odom warns near the search range and auto raises it" PROPERTIES
  FIXTURES_REQUIRED interval_fast)

# Bad values name the flag; a motion-vector log has no pictures to re-encode.
function(interval_refuses name regex)
  add_test(NAME "tools: mvnav-odom refuses ${name}" COMMAND $<TARGET_FILE:mvnav-odom> ${ARGN})
  set_tests_properties("tools: mvnav-odom refuses ${name}" PROPERTIES FIXTURES_REQUIRED interval_fast
    PASS_REGULAR_EXPRESSION "${regex}" FAIL_REGULAR_EXPRESSION "internal error|Segmentation|Aborted")
endfunction()
interval_refuses("--reference-interval 0" "--reference-interval 0: expected 'auto' or a whole number"
                 ${INTERVAL_TMP}/fast.mp4 -o ${INTERVAL_TMP}/bad.csv --reference-interval 0)
interval_refuses("--reference-interval fast" "--reference-interval fast: expected 'auto'"
                 ${INTERVAL_TMP}/fast.mp4 -o ${INTERVAL_TMP}/bad.csv --reference-interval fast)
interval_refuses("--reference-interval on a log" "--reference-interval 4 needs a video input: '.*fast_mvs.csv' is a motion-vector log"
                 ${INTERVAL_TMP}/fast_mvs.csv -o ${INTERVAL_TMP}/bad.csv --reference-interval 4)
interval_refuses("--me-range-px 100" "--me-range-px"
                 ${INTERVAL_TMP}/fast.mp4 -o ${INTERVAL_TMP}/bad.csv --me-range-px 100)

# A fixed interval: one CSV row per encoded frame, at the camera frame's index and time.
add_test(NAME "tools: mvnav-odom --reference-interval 5 writes every 5th frame"
         COMMAND $<TARGET_FILE:mvnav-odom> ${INTERVAL_TMP}/fast.mp4 --reference-interval 5 -o -)
set_tests_properties("tools: mvnav-odom --reference-interval 5 writes every 5th frame" PROPERTIES
  FIXTURES_REQUIRED interval_fast
  PASS_REGULAR_EXPRESSION "\n0,0\\.000000,I,[^\n]*\n5,0\\.500000,P,[^\n]*\n10,1\\.000000,P,[^\n]*\n15,1\\.500000,P,[^\n]*\n20,2\\.000000,P,.*mean reference interval 5\\.00 frames \\(fixed\\)")

# A 90 deg turn at 7 deg/s that starts at once after 0.5 s at rest (10 fps, carpet): the
# still robot's interval is 4 frames, and that first 2.8 deg step of the turn is mostly
# intra-coded (no estimate); auto re-measures it frame by frame and ends within 0.5 % of 90 deg.
add_test(NAME "tools: mvnav-odom interval: make the turn clip"
         COMMAND $<TARGET_FILE:mvnav-sim> --segment 0,7,12.857142857 --fps 10 --surface carpet -q
                 -o ${INTERVAL_TMP}/turn.mp4 --truth ${INTERVAL_TMP}/turn_truth.csv)
set_tests_properties("tools: mvnav-odom interval: make the turn clip" PROPERTIES FIXTURES_SETUP interval_turn)
add_test(NAME "tools: mvnav-odom --reference-interval auto re-measures a turn that starts from rest"
         COMMAND $<TARGET_FILE:mvnav-odom> ${INTERVAL_TMP}/turn.mp4 --reference-interval auto -o ${INTERVAL_TMP}/turn.csv)
set_tests_properties("tools: mvnav-odom --reference-interval auto re-measures a turn that starts from rest" PROPERTIES
  FIXTURES_REQUIRED interval_turn
  PASS_REGULAR_EXPRESSION "angle (89\\.[5-9][0-9]|90\\.[0-3][0-9]|90\\.4[0-5]) deg.*[1-9][0-9]* steps? re-measured frame by frame"
  FAIL_REGULAR_EXPRESSION "internal error|Segmentation|Aborted")
