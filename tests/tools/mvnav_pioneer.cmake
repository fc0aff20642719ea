# mvnav-pioneer against the simulated robot on a pty (mvnav-pioneer-sim): whole sessions,
# fault injection on a real tty, Ctrl-C and a vanishing port; plus help and bad flags.
if(NOT TARGET mvnav-pioneer OR NOT TARGET mvnav-pioneer-sim)
  return()
endif()
set(PIO $<TARGET_FILE:mvnav-pioneer>)
set(PIO_SIM $<TARGET_FILE:mvnav-pioneer-sim>)
set(PIO_TMP ${MVNAV_TOOL_TMP}/pioneer)
set(PIO_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/scripts/pioneer_session.sh)

add_test(NAME "tools: mvnav-pioneer --help" COMMAND ${PIO} --help)
set_tests_properties("tools: mvnav-pioneer --help" PROPERTIES
  PASS_REGULAR_EXPRESSION "--port.*info.*drive.*stop.*monitor")
add_test(NAME "tools: mvnav-pioneer drive --help" COMMAND ${PIO} --port x drive --help)
set_tests_properties("tools: mvnav-pioneer drive --help" PROPERTIES PASS_REGULAR_EXPRESSION "--vel-mm-s.*--rvel-deg-s.*--seconds")
add_test(NAME "tools: mvnav-pioneer-sim --help" COMMAND ${PIO_SIM} --help)
set_tests_properties("tools: mvnav-pioneer-sim --help" PROPERTIES PASS_REGULAR_EXPRESSION "--stale-open.*--pose-out")

# pio_session(name mode [sim flags...]): one pty session, checked by the script.
function(pio_session name mode)
  string(MAKE_C_IDENTIFIER "${name}" dir)
  add_test(NAME "tools: mvnav-pioneer ${name}"
           COMMAND bash ${PIO_SCRIPT} ${PIO_SIM} ${PIO} ${PIO_TMP}/${dir} ${mode} ${ARGN})
  set_tests_properties("tools: mvnav-pioneer ${name}" PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "(^|\n)OK\n"
                       FAIL_REGULAR_EXPRESSION "FAIL:")
endfunction()
# 200 mm/s for 2 s = 400 mm (accel and decel limits are symmetric, so the ramps cancel);
# 20 mm covers the SIP-cycle granularity of the stop and scheduling jitter.
pio_session("drive forward against the sim" drive:200:0:2:400:0:0:20:0.5)
pio_session("drive a turn against the sim" drive:0:30:1.5:0:0:45:1:3)
pio_session("drive through bad checksums, split packets, garbage and a stale session"
  drive:200:0:2:400:0:0:20:0.5 --bad-checksum-every 3 --split-packets --garbage-bytes 4 --stale-open)
pio_session("drive across the X counter rollover" drive:300:0:2:43900:0:0:20:0.5 --start-x-mm 43300)
pio_session("Ctrl-C while driving sends STOP" interrupt:200:1.2)
pio_session("a port that vanishes mid-drive" vanish:200)
pio_session("a robot that never answers" timeout --silent)
pio_session("monitor streams SIPs" monitor)
pio_session("info prints identity and a SIP" info:Rover:p2at8 --name Rover --subclass p2at8)
pio_session("stop" stop)

# The wait for the simulator's pty path (scripts/wait_for_pty.sh): a simulator that starts
# late (8 s, as under sanitizers) is waited for; one that exits first, or takes longer than
# MVNAV_TEST_PTY_TIMEOUT_S, ends the wait at once with the reason.
set(PIO_SLOW_SIM ${CMAKE_CURRENT_SOURCE_DIR}/scripts/slow_start.sh)
add_test(NAME "tools: mvnav-pioneer session waits for a simulator that starts late"
         COMMAND ${CMAKE_COMMAND} -E env MVNAV_SLOW_START_SIM=${PIO_SIM} MVNAV_SLOW_START_S=8
                 bash ${PIO_SCRIPT} ${PIO_SLOW_SIM} ${PIO} ${PIO_TMP}/slow_start stop)
set_tests_properties("tools: mvnav-pioneer session waits for a simulator that starts late" PROPERTIES
  TIMEOUT 60 PASS_REGULAR_EXPRESSION "(^|\n)OK\n" FAIL_REGULAR_EXPRESSION "FAIL:")
add_test(NAME "tools: mvnav-pioneer session stops waiting when the simulator exits"
         COMMAND bash ${PIO_SCRIPT} ${PIO_SIM} ${PIO} ${PIO_TMP}/sim_exits stop --bogus)
set_tests_properties("tools: mvnav-pioneer session stops waiting when the simulator exits" PROPERTIES
  TIMEOUT 10 PASS_REGULAR_EXPRESSION "FAIL: the simulator exited before printing its pty path")
add_test(NAME "tools: mvnav-pioneer session gives up after MVNAV_TEST_PTY_TIMEOUT_S"
         COMMAND ${CMAKE_COMMAND} -E env MVNAV_TEST_PTY_TIMEOUT_S=2 MVNAV_SLOW_START_SIM=${PIO_SIM} MVNAV_SLOW_START_S=6
                 bash ${PIO_SCRIPT} ${PIO_SLOW_SIM} ${PIO} ${PIO_TMP}/sim_late stop)
set_tests_properties("tools: mvnav-pioneer session gives up after MVNAV_TEST_PTY_TIMEOUT_S" PROPERTIES
  TIMEOUT 10 PASS_REGULAR_EXPRESSION "FAIL: no pty path from the simulator within 2 s")

add_test(NAME "tools: mvnav-pioneer refuses a missing port" COMMAND ${PIO} --port /dev/no-such-tty info)
set_tests_properties("tools: mvnav-pioneer refuses a missing port" PROPERTIES
  PASS_REGULAR_EXPRESSION "mvnav-pioneer: error: serial port '/dev/no-such-tty': cannot open: No such file")
add_test(NAME "tools: mvnav-pioneer refuses a bad baud rate" COMMAND ${PIO} --port /dev/null --baud 1234 info)
set_tests_properties("tools: mvnav-pioneer refuses a bad baud rate" PROPERTIES PASS_REGULAR_EXPRESSION "baud rate 1234: expected one of")
add_test(NAME "tools: mvnav-pioneer refuses a too fast drive" COMMAND ${PIO} --port /dev/null drive --vel-mm-s 5000 --seconds 1)
set_tests_properties("tools: mvnav-pioneer refuses a too fast drive" PROPERTIES PASS_REGULAR_EXPRESSION "--vel-mm-s 5000: expected -1200..1200")
add_test(NAME "tools: mvnav-pioneer needs a subcommand" COMMAND ${PIO} --port /dev/null)
set_tests_properties("tools: mvnav-pioneer needs a subcommand" PROPERTIES WILL_FAIL TRUE)
