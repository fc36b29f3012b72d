#!/bin/sh
# A step that fails: says why on stderr, then exits 3.
echo "$PAREX_RUN $PAREX_STEP" >>"$PAREX_TEST_COUNTS/$PAREX_AGENT-fail"
echo "progress 0.1"
echo "the gripper is stuck at $1" >&2
exit 3
