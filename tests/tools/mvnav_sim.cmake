# mvnav-sim: help, truth, encoding with each codec, effects, and refusal of bad input.
#
# This file is two things. Included by tests/tools/CMakeLists.txt it adds the tests.
# Run as a script (cmake -DSIM=... -DRC=... -DREGEX=... -DARGS=a|b|c [-DABSENT=file]
# [-DEXISTS=file] [-DPRELOAD=lib] -P mvnav_sim.cmake) it runs mvnav-sim once and checks the exit code,
# the message on stderr (or stdout) and which files exist afterwards: ctest alone cannot
# check an exit code and a message at once.
if(CMAKE_SCRIPT_MODE_FILE)
  string(REPLACE "|" ";" args "${ARGS}")
  if(ABSENT)
    file(REMOVE ${ABSENT})
  endif()
  if(PRELOAD)
    set(ENV{LD_PRELOAD} ${PRELOAD})
  endif()
  execute_process(COMMAND ${SIM} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(all "${out}${err}")
  if(NOT rc EQUAL RC)
    message(FATAL_ERROR "mvnav-sim ${args}: exit code ${rc}, expected ${RC}\n${all}")
  endif()
  if(NOT all MATCHES "${REGEX}")
    message(FATAL_ERROR "mvnav-sim ${args}: output does not match '${REGEX}':\n${all}")
  endif()
  if(all MATCHES "internal error|Segmentation|Aborted|terminate called")
    message(FATAL_ERROR "mvnav-sim ${args}: crashed or internal error:\n${all}")
  endif()
  if(ABSENT AND EXISTS ${ABSENT})
    message(FATAL_ERROR "mvnav-sim ${args}: left '${ABSENT}' behind")
  endif()
  if(EXISTS_FILE AND NOT EXISTS ${EXISTS_FILE})
    message(FATAL_ERROR "mvnav-sim ${args}: did not write '${EXISTS_FILE}'")
  endif()
  return()
endif()

set(SIM $<TARGET_FILE:mvnav-sim>)
set(SIM_TMP ${MVNAV_TOOL_TMP}/sim)
file(MAKE_DIRECTORY ${SIM_TMP})
set(SIM_SCRIPT ${CMAKE_CURRENT_LIST_FILE})
# Small and quick: 160x120, a small procedural texture, no still time unless asked.
set(SIM_SMALL --size 160x120 --surface-size-px 256 -q)
set(SIM_FAST ${SIM_SMALL} --still-before-s 0 --still-after-s 0)

# sim_run(name rc regex [ABSENT file] [EXISTS file] [PRELOAD library] ARGS args...)
function(sim_run name rc regex)
  cmake_parse_arguments(S "" "ABSENT;EXISTS;PRELOAD" "ARGS" ${ARGN})
  string(REPLACE ";" "|" joined "${S_ARGS}")
  add_test(NAME "tools: mvnav-sim ${name}"
           COMMAND ${CMAKE_COMMAND} -DSIM=${SIM} -DRC=${rc} "-DREGEX=${regex}" "-DARGS=${joined}"
                   -DABSENT=${S_ABSENT} -DEXISTS_FILE=${S_EXISTS} -DPRELOAD=${S_PRELOAD} -P ${SIM_SCRIPT})
endfunction()

add_test(NAME "tools: mvnav-sim --help" COMMAND ${SIM} --help)
set_tests_properties("tools: mvnav-sim --help" PROPERTIES
  PASS_REGULAR_EXPRESSION "--segment V_CM_S,W_DEG_S,SECONDS.*counter-clockwise.*edge_dist_cm")
add_test(NAME "tools: mvnav-sim --version" COMMAND ${SIM} --version)
set_tests_properties("tools: mvnav-sim --version" PROPERTIES PASS_REGULAR_EXPRESSION "${PROJECT_VERSION}")

# Ground truth on stdout: still, then 10 cm/s for 1 s, then still; and a quarter turn.
sim_run("writes the truth of a straight run" 0
  "frame,time_s,x_cm,y_cm,yaw_deg\n0,0.000000,0.000000,0.000000,0.000000\n.*\n8,0.800000,3.000000,0.000000,0.000000\n.*\n20,2.000000,10.000000,0.000000,0.000000\n$"
  ARGS ${SIM_SMALL} --segment 10,0,1 --truth -)
sim_run("writes the truth of a turn on the spot" 0
  "\n10,1.000000,0.000000,0.000000,90.000000\n$"
  ARGS ${SIM_FAST} --segment 0,90,1 --truth -)
# An arc: 10 cm/s at 90 deg/s for 1 s ends at (r, r), r = 10/(pi/2) = 6.366198 cm.
sim_run("writes the truth of an arc" 0 "\n10,1.000000,6.366198,6.366198,90.000000\n$"
  ARGS ${SIM_FAST} --segment 10,90,1 --truth -)
sim_run("writes the edge distance" 0
  "frame,time_s,x_cm,y_cm,yaw_deg,edge_dist_cm\n0,0.000000,0.000000,0.000000,0.000000,50.000000\n.*\n5,0.500000,10.000000,0.000000,0.000000,40.000000\n"
  ARGS ${SIM_FAST} --segment 20,0,0.5 --edge-distance-cm 50 --truth -)

# Encoding: each codec, output renamed into place; the summary reports the timings.
sim_run("encodes mpeg4" 0 "render [0-9.]+ ms/frame.*encode\\+decode \\(mpeg4\\) [0-9.]+ ms/frame.*frames/s"
  EXISTS ${SIM_TMP}/fwd_mpeg4.mp4
  ARGS --size 160x120 --surface-size-px 256 --segment 10,0,1 --output ${SIM_TMP}/fwd_mpeg4.mp4 --quality 5 --gop 30)
sim_run("encodes h264 with libx264" 0 "encode\\+decode \\(libx264\\)" EXISTS ${SIM_TMP}/fwd_h264.mkv
  ARGS --size 160x120 --surface-size-px 256 --segment 10,0,1 --output ${SIM_TMP}/fwd_h264.mkv --codec h264)
sim_run("encodes mpeg2video" 0 "encode\\+decode \\(mpeg2video\\)" EXISTS ${SIM_TMP}/fwd_mpeg2.mpg
  ARGS --size 160x120 --surface-size-px 256 --segment 10,0,0.5 --output ${SIM_TMP}/fwd_mpeg2.mpg --codec mpeg2video)
sim_run("encodes h263" 0 "encode\\+decode \\(h263p?\\)" EXISTS ${SIM_TMP}/fwd_h263.avi
  ARGS --size 176x144 --surface-size-px 256 --segment 10,0,0.5 --output ${SIM_TMP}/fwd_h263.avi --codec h263)
sim_run("writes the motion-vector log" 0 "frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y.*\n1,0.1,P,-1,16,16,"
  ARGS ${SIM_FAST} --segment 10,0,1 --mv-log -)
sim_run("renders the shipped brick texture" 0 "^$"
  ARGS ${SIM_FAST} --segment 10,10,0.5 --texture ${MVNAV_TESTDATA_DIR}/textures/brick.png --texel-cm 0.25)
sim_run("renders every surface and effect" 0 "render [0-9.]+ ms/frame"
  ARGS --size 160x120 --surface-size-px 256 --segment 10,0,0.5 --surface tiles --noise-sigma 2 --exposure 0.5
       --blur-subframes 3 --flicker 0.05 --glare 80,40,10,60 --rect 60,0,10,10,20,200 --edge-distance-cm 40
       --edge-angle-deg 30 --edge-kind void --seed 7 --frames-dir ${SIM_TMP})
foreach(s glossy paper)
  sim_run("renders the ${s} floor with a drop edge" 0 "^$"
    ARGS ${SIM_FAST} --segment 10,0,0.3 --surface ${s} --edge-distance-cm 20 --edge-kind drop --edge-drop-cm 30)
endforeach()

# Bad input: a clear message naming the flag or file, the documented exit code (2 usage,
# 3 input), no crash, and no output left behind.
file(WRITE ${SIM_TMP}/not_an_image.png "this is a text file, not a PNG\n")
sim_run("refuses a missing texture" 3 "mvnav-sim: error: --texture '.*no_such_texture.png': no such file"
  ABSENT ${SIM_TMP}/never.mp4
  ARGS ${SIM_FAST} --texture ${SIM_TMP}/no_such_texture.png --output ${SIM_TMP}/never.mp4)
sim_run("refuses a text file renamed .png" 3
  "mvnav-sim: error: --texture '.*not_an_image.png': not a readable image \\(expected a PNG\\)"
  ABSENT ${SIM_TMP}/never.mp4
  ARGS ${SIM_FAST} --texture ${SIM_TMP}/not_an_image.png --output ${SIM_TMP}/never.mp4)
sim_run("refuses a directory as texture" 3 "--texture '.*': is a directory" ARGS ${SIM_FAST} --texture ${SIM_TMP})
sim_run("refuses a non-numeric segment field" 2
  "mvnav-sim: error: --segment '10,abc,3': W_DEG_S \\(field 2 of V_CM_S,W_DEG_S,SECONDS\\): expected a number, got 'abc'"
  ABSENT ${SIM_TMP}/never.csv ARGS ${SIM_FAST} --segment 10,abc,3 --truth ${SIM_TMP}/never.csv)
sim_run("refuses a segment with too few fields" 2
  "--segment '10,3': expected V_CM_S,W_DEG_S,SECONDS \\(3 comma-separated numbers\\), got 2 fields"
  ARGS ${SIM_FAST} --segment 10,3)
sim_run("refuses a segment with too many fields" 2 "--segment '10,0,3,4': expected V_CM_S,W_DEG_S,SECONDS.*got 4 fields"
  ARGS ${SIM_FAST} --segment 10,0,3,4)
sim_run("refuses a negative duration" 2 "--segment '10,0,-3': SECONDS must be a positive duration, got -3"
  ARGS ${SIM_FAST} --segment 10,0,-3)
sim_run("refuses a zero duration" 2 "--segment '10,0,0': SECONDS must be a positive duration" ARGS ${SIM_FAST} --segment 10,0,0)
sim_run("refuses an empty segment" 2 "--segment: 1 required V_CM_S,W_DEG_S,SECONDS missing" ARGS ${SIM_FAST} --segment=)
sim_run("refuses a negative still time" 2 "--still-before-s -1: expected a time >= 0 s" ARGS ${SIM_SMALL} --still-before-s -1)
sim_run("refuses a nonsensical still time" 2 "--still-after-s nan: expected a time >= 0 s" ARGS ${SIM_SMALL} --still-after-s nan)
sim_run("refuses a bad frame size" 2 "--size '320': expected WxH in pixels" ARGS --size 320)
sim_run("refuses a bad codec" 2 "--codec: vp9 not in" ARGS ${SIM_FAST} --codec vp9)
sim_run("refuses a quality out of the codec's range" 2
  "--codec mpeg4 --quality 40 .*--output '.*never.mp4': encoder quality for mpeg4 must be 0 \\(default\\) or 1..31"
  ABSENT ${SIM_TMP}/never.mp4 ARGS ${SIM_FAST} --quality 40 --output ${SIM_TMP}/never.mp4)
sim_run("refuses an odd frame size for the encoder" 2 "--size 161x121 --output '.*never.mp4': encoder frame size must be even"
  ABSENT ${SIM_TMP}/never.mp4 ARGS --size 161x121 -q --output ${SIM_TMP}/never.mp4)
sim_run("refuses an unknown container" 2 "--output '.*never.xyz': cannot tell the container of '.*never.xyz'"
  ARGS ${SIM_FAST} --output ${SIM_TMP}/never.xyz)
sim_run("refuses a frame size the h263 encoder has no format for" 2
  "--codec h263 .*--size 4000x3000 --output '.*never.avi': cannot open the h263p? encoder at 4000x3000.*Invalid argument"
  ABSENT ${SIM_TMP}/never.avi ARGS --surface-size-px 256 -q --codec h263 --size 4000x3000 --output ${SIM_TMP}/never.avi)
# The same refusals under LeakSanitizer (preloaded; not in a sanitizer build, which has its
# own): a leak on the error path turns exit 2 into LSan's exit code.
find_library(MVNAV_LSAN_RUNTIME NAMES liblsan.so.0 lsan)
if(MVNAV_LSAN_RUNTIME AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  sim_run("refuses an unknown container without leaking" 2 "cannot tell the container of '.*never.xyz'"
    PRELOAD ${MVNAV_LSAN_RUNTIME} ARGS ${SIM_FAST} --output ${SIM_TMP}/never.xyz)
  sim_run("refuses a frame size the h263 encoder has no format for without leaking" 2 "cannot open the h263p? encoder"
    PRELOAD ${MVNAV_LSAN_RUNTIME} ARGS --surface-size-px 256 -q --codec h263 --size 4000x3000 --output ${SIM_TMP}/never.avi)
endif()
sim_run("refuses a bad glare spot" 2 "--glare '1,2,3': expected U_PX,V_PX,RADIUS_PX,STRENGTH" ARGS ${SIM_FAST} --glare 1,2,3)
sim_run("refuses a bad rectangle" 2 "--rect '1,2,-3,4': LENGTH_CM and WIDTH_CM must be positive"
  ARGS ${SIM_FAST} --rect 1,2,-3,4)
sim_run("refuses an out-of-range noise" 2 "noise sigma must be 0..64 grey levels, got 100" ARGS ${SIM_FAST} --noise-sigma 100)
sim_run("refuses an exposure above 1" 2 "exposure fraction must be 0..1, got 2" ARGS ${SIM_FAST} --exposure 2)
sim_run("refuses a negative camera height" 2 "--height-cm -5: expected a positive height" ARGS ${SIM_FAST} --height-cm -5)
sim_run("refuses both texture and surface" 2 "excludes" ARGS ${SIM_FAST} --surface tiles --texture ${SIM_TMP}/x.png)
sim_run("refuses an output in a missing directory" 3 "--output '.*nowhere/x.mp4': directory '.*nowhere' does not exist"
  ARGS ${SIM_FAST} --output ${SIM_TMP}/nowhere/x.mp4)
sim_run("refuses a missing frames directory" 3 "--frames-dir '.*nowhere': not an existing directory"
  ARGS ${SIM_FAST} --frames-dir ${SIM_TMP}/nowhere)
sim_run("refuses video on stdout" 2 "--output -: the video cannot go to stdout" ARGS ${SIM_FAST} --output -)
sim_run("refuses two outputs on stdout" 2 "--truth - and --mv-log - both on stdout" ARGS ${SIM_FAST} --truth - --mv-log -)
sim_run("refuses an unknown flag" 2 "--bogus" ARGS ${SIM_FAST} --bogus)
