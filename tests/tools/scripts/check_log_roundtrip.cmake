# The log written by --dump-mvs reads back as input with the same frames and vectors, and
# dumping it again gives the identical file.
execute_process(COMMAND ${ODOM} ${MEDIA}/good_mvs.csv --dump-mvs ${MEDIA}/good_mvs2.csv
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "reading the log failed: ${err}")
endif()
file(SHA256 ${MEDIA}/good_mvs.csv a)
file(SHA256 ${MEDIA}/good_mvs2.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "log -> log is not identical")
endif()
if(NOT err MATCHES "[0-9]+ frames .* [1-9][0-9]* vectors")
  message(FATAL_ERROR "unexpected summary: ${err}")
endif()
