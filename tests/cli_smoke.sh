#!/usr/bin/env bash
# The command line as a user meets it: help, version, exit codes.
set -u
umbra=$1; src=$2; shared=$3
fail=0
check() { local want=$1; shift; "$@" >/tmp/umbra_cli_out 2>&1; local rc=$?; if [ "$rc" != "$want" ]; then echo "FAIL (rc $rc, want $want): $*"; cat /tmp/umbra_cli_out; fail=1; fi; }
check 0 "$umbra" --help
check 0 "$umbra" --version
check 1 "$umbra"
check 1 "$umbra" nosuchcommand
check 0 "$umbra" validate --help
check 2 "$umbra" validate /nonexistent/file.xml
if [ -d "$shared/scenarios" ]; then
  check 0 "$umbra" validate "$shared/scenarios/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml"
  grep -q "lanelets 15: sidewalk 3, urban 12" /tmp/umbra_cli_out || { echo "FAIL: validate summary"; cat /tmp/umbra_cli_out; fail=1; }
fi
"$umbra" validate /nonexistent/file.xml 2>&1 | grep -q "^error: /nonexistent/file.xml: cannot open" || { echo "FAIL: error format"; fail=1; }
exit $fail
