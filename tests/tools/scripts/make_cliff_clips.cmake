cmake_minimum_required(VERSION 3.20)  # policies NEW: quoted strings are not variables
# Makes the clips of the live-path tests with mvnav-sim (-DSIM=exe -DDIR=dir):
#   edge.mp4 (+ edge_truth.csv): 15 cm/s head on toward a 30 cm drop 110 cm ahead of the
#            camera's foot point (the camera reaches it after 7.3 s; the clip lasts 7.5 s);
#   flat.mp4, flat.avi: 3 s at 15 cm/s over the same floor, no edge (36 frames);
#   cut.avi: the first 150 kB of flat.avi (a file that stops mid-run).
set(common --surface-size-px 512 -q --still-after-s 0)
foreach(run "15,0,7;--edge-distance-cm;110;--edge-drop-cm;30;--output;${DIR}/edge.mp4;--truth;${DIR}/edge_truth.csv"
            "15,0,3;--output;${DIR}/flat.mp4" "15,0,3;--output;${DIR}/flat.avi")
  execute_process(COMMAND ${SIM} ${common} --segment ${run} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "mvnav-sim --segment ${run}: exit ${rc}\n${err}")
  endif()
endforeach()
execute_process(COMMAND head -c 150000 ${DIR}/flat.avi OUTPUT_FILE ${DIR}/cut.avi RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cannot write ${DIR}/cut.avi")
endif()
