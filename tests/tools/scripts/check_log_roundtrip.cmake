# The log written by --dump-mvs reads back as input with the same frames and vectors, and
# dumping it again gives the identical file.
execute_process(COMMAND ${ODOM} ${MEDIA}/good_mvs.csv -o ${MEDIA}/good_odom2.csv --dump-mvs ${MEDIA}/good_mvs2.csv
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "reading the log failed: ${err}")
endif()
file(SHA256 ${MEDIA}/good_mvs.csv a)
file(SHA256 ${MEDIA}/good_mvs2.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "log -> log is not identical")
endif()
if(NOT err MATCHES "[0-9]+ frames \\(motion-vector log 160x128\\)")
  message(FATAL_ERROR "unexpected summary: ${err}")
endif()
# ... and the odometry of the log equals the odometry of the video read from its vectors alone
# (--refine-iterations 0; by default a video's blocks are measured on its pictures).
execute_process(COMMAND ${ODOM} ${MEDIA}/good.mp4 --refine-iterations 0 -o ${MEDIA}/good_odom.csv
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "mvnav-odom --refine-iterations 0 failed: ${err}")
endif()
file(SHA256 ${MEDIA}/good_odom.csv c)
file(SHA256 ${MEDIA}/good_odom2.csv d)
if(NOT c STREQUAL d)
  message(FATAL_ERROR "odometry from the log differs from odometry from the video")
endif()
