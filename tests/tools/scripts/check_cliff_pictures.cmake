cmake_minimum_required(VERSION 3.20)  # policies NEW: quoted strings are not variables
# Runs mvnav-cliff --realtime with --overlay and snapshots on an edge approach clip, then
# checks: exit 0; snapshots exactly of frames 0, 20, 50, 60 (20, 60 asked; every 50th), all
# PNGs of one size, 640 wide (the 320 px frame at x2); the overlay video decodes (mvnav-odom
# reads it) at that size with as many frames as the tool says it wrote, and that is the
# CSV's row count minus the frames it reports left out, at least 90 % of the rows; no .part.
#   -DCLIFF=exe -DODOM=exe -DCLIP=edge.mp4 -DOUT=dir
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${CLIFF} ${CLIP} --realtime -o ${OUT}/cliff.csv --overlay ${OUT}/overlay.mp4 --snapshot 20
                        --snapshot 60 --snapshot-every 50 --snapshot-dir ${OUT}
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mvnav-cliff failed (${rc}): ${err}")
endif()
if(NOT err MATCHES "pictures: ([0-9]+) overlay frames, ([0-9]+) snapshots, ([0-9]+) frames left out")
  message(FATAL_ERROR "no picture summary in: ${err}")
endif()
set(ov_frames ${CMAKE_MATCH_1})
set(snaps ${CMAKE_MATCH_2})
set(left_out ${CMAKE_MATCH_3})
file(STRINGS ${OUT}/cliff.csv rows)
list(LENGTH rows n)
math(EXPR n "${n} - 1")  # the header
math(EXPR sum "${ov_frames} + ${left_out}")
math(EXPR min_frames "${n} * 9 / 10")
if(NOT sum EQUAL n OR ov_frames LESS min_frames)
  message(FATAL_ERROR "${n} CSV rows, ${ov_frames} overlay frames + ${left_out} left out (want the sum = rows, "
                      ">= ${min_frames} painted)")
endif()
file(GLOB pngs RELATIVE ${OUT} ${OUT}/*.png)
list(SORT pngs)
set(want "edge_frame000000.png;edge_frame000020.png;edge_frame000050.png;edge_frame000060.png")
if(NOT pngs STREQUAL want OR NOT snaps EQUAL 4)
  message(FATAL_ERROR "snapshots: got '${pngs}' (${snaps} reported), expected '${want}'")
endif()
set(size "")
foreach(p ${pngs})
  file(READ ${OUT}/${p} head LIMIT 24 HEX)
  if(NOT head MATCHES "^89504e470d0a1a0a0000000d49484452")
    message(FATAL_ERROR "${p} is not a PNG (header ${head})")
  endif()
  string(SUBSTRING "${head}" 32 8 wh)
  string(SUBSTRING "${head}" 40 8 hh)
  math(EXPR w "0x${wh}")
  math(EXPR h "0x${hh}")
  if(size AND NOT size STREQUAL "${w}x${h}")
    message(FATAL_ERROR "${p} is ${w}x${h}, other snapshots ${size}")
  endif()
  set(size "${w}x${h}")
endforeach()
# 320 px at x2; taller than 480 px: margin above, the bars and the panel below.
if(NOT w EQUAL 640 OR h LESS 560 OR NOT h LESS 1000)
  message(FATAL_ERROR "snapshot size ${w}x${h}: expected 640 wide and 560..1000 high")
endif()
execute_process(COMMAND ${ODOM} ${OUT}/overlay.mp4 -o ${OUT}/overlay_odom.csv RESULT_VARIABLE rc ERROR_VARIABLE err2)
if(NOT rc EQUAL 0 OR NOT err2 MATCHES "${ov_frames} frames \\(mpeg4 video ${w}x${h}\\)")
  message(FATAL_ERROR "overlay video: expected ${ov_frames} frames of ${w}x${h}, mvnav-odom said: ${err2}")
endif()
file(GLOB parts ${OUT}/*.part)
if(parts)
  message(FATAL_ERROR "left behind: ${parts}")
endif()
message(STATUS "cliff pictures OK: ${ov_frames}/${n} overlay frames of ${w}x${h}, ${pngs}")
