cmake_minimum_required(VERSION 3.20)  # policies NEW: quoted strings are not variables
# Runs a tool once; checks its exit code and that stderr matches a regex, and that it did
# not crash.   -DCLIFF=exe -DARGS=a|b|c -DRC=code -DREGEX=stderr-regex
string(REPLACE "|" ";" args "${ARGS}")
execute_process(COMMAND ${CLIFF} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL RC)
  message(FATAL_ERROR "${CLIFF} ${args}: exit code ${rc}, expected ${RC}\n${err}")
endif()
if(NOT "${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "${CLIFF} ${args}: stderr does not match '${REGEX}':\n${err}")
endif()
if("${err}" MATCHES "internal error|Segmentation|Aborted|terminate called")
  message(FATAL_ERROR "${CLIFF} ${args}: crashed:\n${err}")
endif()
