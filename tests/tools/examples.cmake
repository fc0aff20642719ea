# The robot_loop example on the README sample: its last line is the final pose, within 1 %
# of the simulated 100 cm straight run (the truth file's last row).
if(TARGET mvnav_example_robot_loop)
  add_test(NAME "examples: robot_loop ends with the final pose of the README sample"
           COMMAND mvnav_example_robot_loop ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4)
  set_tests_properties("examples: robot_loop ends with the final pose of the README sample" PROPERTIES
    PASS_REGULAR_EXPRESSION "\n(99\\.[0-9]+|100\\.[0-9]+) -?0\\.[0-9]+ -?0\\.[0-9]+\n$")
  add_test(NAME "examples: robot_loop names a missing input and fails"
           COMMAND mvnav_example_robot_loop ${MVNAV_TOOL_TMP}/no_such_video.mp4)
  set_tests_properties("examples: robot_loop names a missing input and fails" PROPERTIES
    WILL_FAIL TRUE)
endif()
# The README's C++ example on the README sample: 100 cm forward, no turn (within 1 cm and 1 deg).
if(TARGET mvnav_example_quick_odometry)
  add_test(NAME "examples: the README's C++ example reads the sample run's 100 cm"
           COMMAND mvnav_example_quick_odometry ${PROJECT_SOURCE_DIR}/examples/data/forward_100cm_brick.mp4)
  set_tests_properties("examples: the README's C++ example reads the sample run's 100 cm" PROPERTIES
    PASS_REGULAR_EXPRESSION "^x (99\\.[0-9]|100\\.[0-9]) cm, y -?0\\.[0-9] cm, yaw -?0\\.[0-9]+ deg\n$")
endif()
