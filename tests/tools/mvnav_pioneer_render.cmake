# mvnav-pioneer-sim --render-to: the closed loop's camera (frames rendered from the simulated
# robot's true pose into a FIFO, truth CSV, summary), driven by mvnav-pioneer over the pty.
if(NOT TARGET mvnav-pioneer OR NOT TARGET mvnav-pioneer-sim)
  return()
endif()
add_test(NAME "tools: mvnav-pioneer-sim --render-to streams frames from the true pose while mvnav-pioneer drives"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pioneer_render.sh $<TARGET_FILE:mvnav-pioneer-sim>
                 $<TARGET_FILE:mvnav-pioneer> ${MVNAV_TOOL_TMP}/pioneer_render)
set_tests_properties("tools: mvnav-pioneer-sim --render-to streams frames from the true pose while mvnav-pioneer drives"
  PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "(^|\n)OK\n" FAIL_REGULAR_EXPRESSION "FAIL:")
add_test(NAME "tools: mvnav-pioneer-sim --render-to refuses bad flags"
         COMMAND $<TARGET_FILE:mvnav-pioneer-sim> --render-to ${MVNAV_TOOL_TMP}/x.raw --size 320by240)
set_tests_properties("tools: mvnav-pioneer-sim --render-to refuses bad flags" PROPERTIES
  PASS_REGULAR_EXPRESSION "mvnav-pioneer-sim: error: --size '320by240': expected WxH")
add_test(NAME "tools: mvnav-pioneer-sim --render-to refuses a missing directory"
         COMMAND $<TARGET_FILE:mvnav-pioneer-sim> --render-to /no/such/dir/frames.raw)
set_tests_properties("tools: mvnav-pioneer-sim --render-to refuses a missing directory" PROPERTIES
  PASS_REGULAR_EXPRESSION "--render-to '/no/such/dir/frames.raw': directory '/no/such/dir' does not exist")
