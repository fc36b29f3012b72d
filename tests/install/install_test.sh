#!/usr/bin/env bash
# parex installed into a staging prefix: the tree is complete, every program starts from it and
# loads nothing of the build tree, examples/sciroc_robot builds against the stage alone, and the
# SciRoc 3-robot plan runs with three of its robots and the installed diners, on each vendor.
# Processes: per vendor three sciroc-robot and one parex-agent (the diners), stopped with SIGTERM
# (SIGKILL after 10 s) once the executor ends, and always on exit.
# usage: tests/install/install_test.sh BUILD_DIR SOURCE_DIR [DOMAIN_ID]
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$2" && pwd)
domain=${3:-98}
work=$(mktemp -d)
stage="$work/stage/usr"
pids=()
stop_all() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for _ in $(seq 100); do
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  pids=()
}
trap 'stop_all; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== cmake --install into $stage"
cmake --install "$build" --prefix "$stage" >"$work/install.log"
for f in bin/parex-executor bin/parex-agent bin/parex-ctl bin/parex-spy bin/parex-plan bin/parex-keys bin/parex-bench \
         lib/libparex_bus.so lib/libparex_agents.so lib/libparex_client.so lib/libparex_pddl.so lib/libparex_bt.so \
         lib/cmake/parex/parexConfig.cmake lib/cmake/parex/parexConfigVersion.cmake lib/cmake/parex/parexTargets.cmake \
         include/parex/agents/agent.hpp include/parex/bus/version.hpp include/parex/client/client.hpp include/parex/pddl/loader.hpp \
         share/parex/configs/sciroc/fleet.yaml share/parex/configs/dds/env.sh share/doc/parex/copyright; do
  [ -e "$stage/$f" ] || fail "the install has no $f"
done

echo "== every installed program starts, and loads nothing of the build tree"
for p in "$stage"/bin/*; do
  "$p" --help >/dev/null 2>&1 || fail "$(basename "$p") --help failed from the stage"
  # Captured first: under pipefail, `ldd | grep -q` fails when grep stops reading at its match.
  libs=$(ldd "$p")
  if grep -q "$build" <<<"$libs"; then fail "$(basename "$p") loads from the build tree: $(grep "$build" <<<"$libs")"; fi
  if grep -q 'not found' <<<"$libs"; then fail "$(basename "$p"): $(grep 'not found' <<<"$libs")"; fi
done

echo "== examples/sciroc_robot against the stage alone"
env -i PATH=/usr/bin:/bin HOME="$work" cmake -S "$source/examples/sciroc_robot" -B "$work/robot" -G Ninja \
  -DCMAKE_PREFIX_PATH="$stage" -DCMAKE_BUILD_TYPE=Release >"$work/robot-configure.log" 2>&1 ||
  { cat "$work/robot-configure.log"; fail "the example does not configure against the stage"; }
env -i PATH=/usr/bin:/bin HOME="$work" cmake --build "$work/robot" >"$work/robot-build.log" 2>&1 ||
  { cat "$work/robot-build.log"; fail "the example does not build against the stage"; }
robot="$work/robot/sciroc-robot"
if grep -q "$build" "$work/robot/CMakeCache.txt" || grep -q "$build" <<<"$(readelf -d "$robot")"; then
  fail "the example's build refers to the build tree"
fi
libs=$(ldd "$robot")
grep -q "$stage/lib/libparex_agents.so" <<<"$libs" || fail "sciroc-robot does not load the staged libparex_agents: $(grep parex <<<"$libs")"

sciroc="$stage/share/parex/configs/sciroc"
# shellcheck source=/dev/null
. "$stage/share/parex/configs/dds/env.sh"
robot_steps=$(grep -Ec '^[0-9.]+: *\((move|ask_order|prepare_order|serve|collect_payment) ' "$sciroc/plan-3.plan")
for vendor in fastdds cyclonedds; do
  echo "== SciRoc, 3 robots of the example and the installed diners, on $vendor (domain $domain)"
  for r in robot1 robot2 robot3; do
    "$robot" --id "$r" --dds "$vendor" --domain-id "$domain" --time-scale 0.05 >"$work/$r-$vendor.out" 2>"$work/$r-$vendor.err" &
    pids+=($!)
  done
  "$stage/bin/parex-agent" --fleet "$sciroc/fleet.yaml" --id diners --dds "$vendor" --domain-id "$domain" --time-scale 0.05 \
    >/dev/null 2>"$work/diners-$vendor.err" &
  pids+=($!)
  status=0
  timeout 120 "$stage/bin/parex-executor" "$sciroc/domain.pddl" "$sciroc/problem-3.pddl" "$sciroc/plan-3.plan" --dds "$vendor" \
    --domain-id "$domain" --time-scale 0.05 --wait-agents 4 --agent-timeout 60 --trace "$work/trace-$vendor.jsonl" -q \
    >"$work/executor-$vendor.out" 2>"$work/executor-$vendor.err" || status=$?
  stop_all
  [ "$status" = 0 ] || { cat "$work/executor-$vendor.err" "$work"/robot*-"$vendor".err; fail "the executor exited $status on $vendor"; }
  "$stage/bin/parex-plan" check-trace "$sciroc/domain.pddl" "$sciroc/problem-3.pddl" "$work/trace-$vendor.jsonl" >"$work/check-$vendor.out" ||
    { cat "$work/check-$vendor.out"; fail "the $vendor run's trace does not re-validate"; }
  ran=0
  for r in robot1 robot2 robot3; do
    line=$(grep -E "^$r: [0-9]+ steps run" "$work/$r-$vendor.out" || true)
    [ -n "$line" ] || fail "$r did not say what it ran on $vendor: $(cat "$work/$r-$vendor.out" "$work/$r-$vendor.err")"
    ran=$((ran + $(sed -E 's/^[^:]*: ([0-9]+) steps.*/\1/' <<<"$line")))
    echo "   $line"
  done
  [ "$ran" = "$robot_steps" ] || fail "the robots ran $ran steps on $vendor, the plan has $robot_steps robot steps"
  echo "   $(cat "$work/executor-$vendor.out" | tail -1)"
done
echo "== the Python module from the stage"
PYTHONPATH="$stage/lib/python3/dist-packages" python3 - "$stage" "$sciroc" <<'PY' || fail "the staged Python module does not work"
import sys
import parex, parex.plan
stage, sciroc = sys.argv[1], sys.argv[2]
assert parex.__file__.startswith(stage), parex.__file__
r = parex.plan.check(f"{sciroc}/domain.pddl", f"{sciroc}/problem-3.pddl", f"{sciroc}/plan-3.plan")
assert r.valid and len(r.steps) == 26, (r.valid, len(r.steps))
libs = [line.split()[-1] for line in open("/proc/self/maps") if "libparex_agents" in line]
assert libs and all(l.startswith(stage) for l in libs), libs
print(f"parex {parex.__version__} from {parex.__file__}: plan-3 checks, {len(r.steps)} steps")
PY
echo "== SciRoc, 3 robots of examples/python_robot (the staged module) and the installed diners, on cyclonedds"
for r in robot1 robot2 robot3; do
  PYTHONPATH="$stage/lib/python3/dist-packages" python3 "$source/examples/python_robot/robot.py" "$r" --dds cyclonedds --domain-id "$domain" \
    --time-scale 0.05 >"$work/py-$r.out" 2>"$work/py-$r.err" &
  pids+=($!)
done
"$stage/bin/parex-agent" --fleet "$sciroc/fleet.yaml" --id diners --dds cyclonedds --domain-id "$domain" --time-scale 0.05 \
  >/dev/null 2>"$work/diners-py.err" &
pids+=($!)
status=0
timeout 120 "$stage/bin/parex-executor" "$sciroc/domain.pddl" "$sciroc/problem-3.pddl" "$sciroc/plan-3.plan" --dds cyclonedds \
  --domain-id "$domain" --time-scale 0.05 --wait-agents 4 --agent-timeout 60 --trace "$work/trace-py.jsonl" -q \
  >"$work/executor-py.out" 2>"$work/executor-py.err" || status=$?
stop_all
[ "$status" = 0 ] || { cat "$work/executor-py.err" "$work"/py-robot*.err; fail "the executor exited $status with the Python robots"; }
"$stage/bin/parex-plan" check-trace "$sciroc/domain.pddl" "$sciroc/problem-3.pddl" "$work/trace-py.jsonl" >"$work/check-py.out" ||
  { cat "$work/check-py.out"; fail "the Python robots' trace does not re-validate"; }
ran=0
for r in robot1 robot2 robot3; do
  line=$(grep -E "^$r: [0-9]+ steps run" "$work/py-$r.out" || true)
  [ -n "$line" ] || fail "$r (Python) did not say what it ran: $(cat "$work/py-$r.out" "$work/py-$r.err")"
  ran=$((ran + $(sed -E 's/^[^:]*: ([0-9]+) steps.*/\1/' <<<"$line")))
  echo "   $line"
done
[ "$ran" = "$robot_steps" ] || fail "the Python robots ran $ran steps, the plan has $robot_steps robot steps"
echo "install: the staged parex and a robot program built against it ran SciRoc on both vendors, and so did Python robots on the staged module"
