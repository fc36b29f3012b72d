#!/bin/sh
# A step that runs until killed: it writes its process group id, starts a child of its own in the
# same group, and ignores SIGTERM (with `ignore-term`), so a cancel must end it with SIGKILL.
[ "${1:-}" = ignore-term ] && trap '' TERM
echo "$PAREX_RUN $PAREX_STEP" >>"$PAREX_TEST_COUNTS/$PAREX_AGENT-stubborn"
sleep 1000 &
ps -o pgid= $$ | tr -d ' ' >"$PAREX_TEST_COUNTS/$PAREX_AGENT-pgid"
echo "message holding on"
while :; do sleep 0.1; done
