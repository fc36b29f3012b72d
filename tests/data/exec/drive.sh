#!/bin/sh
# A robot's drive for the command performer's tests: counts its own runs (one line per start in
# $PAREX_TEST_COUNTS/$PAREX_AGENT), prints progress and a message, takes the step's planned
# duration in wall time, and exits 0.  drive.sh FROM TO
set -eu
echo "$PAREX_RUN $PAREX_STEP $PAREX_ACTION $PAREX_ARGS" >>"$PAREX_TEST_COUNTS/$PAREX_AGENT"
echo "message driving from $1 to $2"
wall=$(awk "BEGIN { print $PAREX_DURATION * $PAREX_TIME_SCALE / 4 }")
for p in 0.25 0.5 0.75; do
  sleep "$wall"
  echo "progress $p"
done
sleep "$wall"
echo "arrived at $2"
