# mvnav-odom pictures: --overlay, --snapshot, --plot --truth on the README sample; the
# check script verifies content (PNG size, the overlay video decodes with the input's frame
# count at the PNG's size, the map's path ends where the CSV ends). And refusals.
set(PIC ${MVNAV_TOOL_TMP}/pictures)
file(MAKE_DIRECTORY ${PIC})
set(SAMPLE ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4)
set(SAMPLE_TRUTH ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick_truth.csv)
add_test(NAME "tools: mvnav-odom pictures of the sample (overlay, snapshots, map)"
         COMMAND ${CMAKE_COMMAND} -DODOM=${ODOM} -DSAMPLE=${SAMPLE} -DTRUTH=${SAMPLE_TRUTH} -DOUT=${PIC}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_pictures.cmake)
add_test(NAME "tools: mvnav-odom --help lists the picture flags" COMMAND ${ODOM} --help)
set_tests_properties("tools: mvnav-odom --help lists the picture flags" PROPERTIES
  PASS_REGULAR_EXPRESSION "--overlay.*--snapshot.*--snapshot-every.*--plot.*--truth")
odom_refuses("an overlay of a log input" "--overlay/--snapshot need a video input: '.*good_mvs.csv' is a motion-vector log"
             ${MEDIA}/good_mvs.csv --overlay ${PIC}/log.mp4)
set_tests_properties("tools: mvnav-odom refuses an overlay of a log input" PROPERTIES FIXTURES_REQUIRED "tool_media;tool_log")
odom_refuses("a snapshot past the end" "--snapshot 500: '.*forward_100cm_brick.mp4' has no such frame \\(its frames are 0..76\\)"
             ${SAMPLE} -o ${PIC}/past.csv --snapshot 500 --snapshot-dir ${PIC} --plot ${PIC}/past.svg)
odom_refuses("a missing snapshot directory" "--snapshot-dir '.*nodir' is not an existing directory"
             ${SAMPLE} --snapshot 3 --snapshot-dir ${PIC}/nodir)
file(WRITE ${PIC}/bad_truth.csv "frame,time_s,x_cm,y_cm\n0,0,0,0\n")
odom_refuses("a truth file without yaw" "truth file '.*bad_truth.csv':1: no column 'yaw_deg'"
             ${SAMPLE} --plot ${PIC}/bt.svg --truth ${PIC}/bad_truth.csv)
odom_refuses("--truth without --plot" "--truth is drawn on the --plot map" ${SAMPLE} --truth ${SAMPLE_TRUTH})
# A file whose own name reads "{stem}": substituted once, not again and again (it used to hang).
add_test(NAME "tools: mvnav-odom snapshots of a file named {stem}.mp4"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/snapshot_stem.sh ${ODOM} ${SAMPLE} ${PIC}/stem_name)
set_tests_properties("tools: mvnav-odom snapshots of a file named {stem}.mp4" PROPERTIES
  TIMEOUT 120 PASS_REGULAR_EXPRESSION "(^|\n)OK\n")
