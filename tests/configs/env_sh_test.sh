#!/usr/bin/env bash
# configs/dds/env.sh in sh (dash), bash and zsh: it points both vendors at loopback profiles
# that exist, or fails with a message and sets nothing. Starts only shells; no DDS.
# usage: tests/configs/env_sh_test.sh [SOURCE_DIR]
set -u
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
env_sh="$root/configs/dds/env.sh"
failures=0
check='test -f "${CYCLONEDDS_URI#file://}" && test -f "$FASTRTPS_DEFAULT_PROFILES_FILE" && case "$CYCLONEDDS_URI" in file:///*) ;; *) exit 3;; esac'
clean='unset CYCLONEDDS_URI FASTRTPS_DEFAULT_PROFILES_FILE PAREX_DDS_DIR;'

expect_ok() {  # NAME SHELL DIR [ENV...]: sourcing from DIR sets both to existing files
  local name=$1 shell=$2 dir=$3
  shift 3
  if (cd "$dir" && env "$@" "$shell" -c "$clean ${*:+export $*;} . '$env_sh' && $check") 2>/tmp/env_sh_test.err; then
    echo "ok   $name"
  else
    echo "FAIL $name: $(cat /tmp/env_sh_test.err)"
    failures=$((failures + 1))
  fi
}
expect_error() {  # NAME SHELL DIR [ENV...]: sourcing fails, says why, and sets neither
  local name=$1 shell=$2 dir=$3
  shift 3
  local out
  out=$(cd "$dir" && "$shell" -c "$clean ${*:+export $*;} . '$env_sh'; status=\$?; [ -z \"\${CYCLONEDDS_URI:-}\" ] && [ -z \"\${FASTRTPS_DEFAULT_PROFILES_FILE:-}\" ] || exit 9; exit \$status" 2>&1)
  local status=$?
  if [ "$status" = 1 ] && [[ "$out" == *"no loopback profiles found"* ]]; then
    echo "ok   $name"
  else
    echo "FAIL $name: status $status, output: $out"
    failures=$((failures + 1))
  fi
}

elsewhere=$(mktemp -d)
trap 'rm -rf "$elsewhere" /tmp/env_sh_test.err' EXIT

expect_ok "bash, from another folder" bash "$elsewhere"
expect_ok "sh, from the checkout" sh "$root"
expect_ok "sh, from another folder with PAREX_DDS_DIR" sh "$elsewhere" PAREX_DDS_DIR="$root/configs/dds"
if [ -f /usr/share/parex/configs/dds/env.sh ]; then
  expect_ok "sh, from another folder, parex installed" sh "$elsewhere"
else
  expect_error "sh, from another folder without PAREX_DDS_DIR" sh "$elsewhere"
fi
expect_error "bash, PAREX_DDS_DIR that does not exist" bash "$elsewhere" PAREX_DDS_DIR=/nonexistent/dds
expect_error "sh, PAREX_DDS_DIR that does not exist" sh "$root" PAREX_DDS_DIR=/nonexistent/dds
if command -v zsh >/dev/null 2>&1; then
  expect_ok "zsh, from another folder" zsh "$elsewhere"
else
  echo "FAIL zsh is not installed (scripts/setup installs it)"
  failures=$((failures + 1))
fi
[ "$failures" = 0 ] && echo "env.sh: every case as expected"
exit $((failures > 0))
