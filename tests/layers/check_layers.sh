#!/usr/bin/env bash
# The folders are the layers: each may include the public headers (parex/<module>/...) of the
# modules listed for it here and nothing above it; only the two bus backends include a DDS
# vendor's headers or the generated wire types. Prints every include that breaks a rule, as
# file:line, and exits 1 if there is one. The table is the one in each folder's README.
# usage: tests/layers/check_layers.sh [SOURCE_DIR]
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/../.." && pwd)}
cd "$root"

core="pddl graph bt sim report"
bus="bus"
declare -A allowed=(
  [core/pddl]="pddl"
  [core/graph]="pddl graph"
  [core/bt]="pddl graph bt"
  [core/sim]="$core"
  [core/report]="$core"
  [core/bench]="$core"
  [planner_bridge]="$core planner"
  [tools]="$core planner"
  [python]="$core planner $bus agents client"
  [executor/bus]="$bus"
  [executor/groot]="groot"
  [executor/dispatch]="$core planner $bus dispatch"
  [executor/daemon]="$core planner $bus dispatch daemon"
  [executor/client]="$core $bus cli client"
  [executor/cli]="$core planner $bus cli dispatch daemon groot"
  [executor/spy]="$core $bus cli"
  [executor/keys]=""
  [executor/bench]="$core planner $bus cli dispatch daemon client agents"
  [action_agents]="$bus cli agents"
)

bad=0
for folder in "${!allowed[@]}"; do
  [ -d "$folder" ] || { echo "$folder: listed here but missing"; bad=1; continue; }
  ok=" ${allowed[$folder]} "
  while IFS=: read -r file line text; do
    module=$(sed -E 's/.*[<"]parex\/([a-z_]+)\/.*/\1/' <<<"$text")
    if [[ "$ok" != *" $module "* ]]; then
      echo "$file:$line: $folder may not include parex/$module/ (it may use:${ok% })"
      bad=1
    fi
  done < <(grep -rnE '^\s*#\s*include\s*[<"]parex/[a-z_]+/' --include='*.cpp' --include='*.hpp' --include='*.h' --include='*.in' "$folder" || true)
done

# Every folder that holds code is in the table, so a new one cannot slip past it.
while read -r dir; do
  covered=0
  for folder in "${!allowed[@]}"; do [[ "$dir" == "$folder" || "$dir" == "$folder"/* ]] && covered=1; done
  [ "$covered" = 1 ] || { echo "$dir: holds code but has no row in tests/layers/check_layers.sh"; bad=1; }
done < <(find core executor planner_bridge tools action_agents -name '*.cpp' -printf '%h\n' | sort -u)

# Vendor headers and the generated types stay behind the bus interface, one place per vendor.
while IFS=: read -r file line _; do
  case "$file" in
    executor/bus/fastdds/* | executor/bus/cyclonedds/*) ;;
    *) echo "$file:$line: only executor/bus/fastdds and executor/bus/cyclonedds include DDS vendor headers"; bad=1 ;;
  esac
done < <(grep -rnE '^\s*#\s*include\s*[<"](fastdds/|fastrtps/|fastcdr/|dds/|ddsc/|parex\.h"|parexPubSubTypes\.h")' \
           --include='*.cpp' --include='*.hpp' --include='*.h' core executor planner_bridge tools action_agents || true)

[ "$bad" = 0 ] && echo "layers: every include is within its folder's layer"
exit "$bad"
