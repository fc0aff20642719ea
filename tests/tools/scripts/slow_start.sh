#!/bin/bash
# A slow-starting simulator for the pty-wait tests: sleeps MVNAV_SLOW_START_S seconds, then
# runs MVNAV_SLOW_START_SIM with the arguments given (as a sanitizer build starts late).
sleep "${MVNAV_SLOW_START_S:?}"
exec "${MVNAV_SLOW_START_SIM:?}" "$@"
