#!/usr/bin/env bash
# The Debian packages CPack makes from BUILD_DIR: parex holds every program, the shared libraries,
# the configs and the copyright, with Depends: on Debian runtime packages (computed, so it names
# the DDS vendors' libraries); parex-dev holds the headers and the CMake package and depends on
# parex of the same version. The programs of the unpacked parex start. No DDS, no install.
# usage: tests/install/package_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$work" --config "$build/CPackConfig.cmake") >"$work/cpack.log" 2>&1 || { tail -30 "$work/cpack.log"; fail "cpack failed"; }
runtime=$(ls "$work"/parex_*_amd64.deb) || fail "no parex_*_amd64.deb"
dev=$(ls "$work"/parex-dev_*_amd64.deb) || fail "no parex-dev_*_amd64.deb"
version=$(dpkg-deb -f "$runtime" Version)
depends=$(dpkg-deb -f "$runtime" Depends)
echo "parex $version: $(du -h "$runtime" | cut -f1); Depends: $depends"
echo "parex-dev: $(du -h "$dev" | cut -f1); Depends: $(dpkg-deb -f "$dev" Depends)"
for lib in libfastrtps2.9 libddsc0debian libc6 libstdc++6; do
  grep -q "$lib" <<<"$depends" || fail "parex does not depend on $lib: $depends"
done
grep -q "parex (= $version)" <<<"$(dpkg-deb -f "$dev" Depends)" || fail "parex-dev does not depend on parex (= $version)"

dpkg-deb -c "$runtime" | awk '{print $6}' | sed 's|^\./|/|' >"$work/runtime.list"
dpkg-deb -c "$dev" | awk '{print $6}' | sed 's|^\./|/|' >"$work/dev.list"
for f in /usr/bin/parex-executor /usr/bin/parex-agent /usr/bin/parex-ctl /usr/bin/parex-spy /usr/bin/parex-plan /usr/bin/parex-keys \
         /usr/bin/parex-bench /usr/bin/parex-core-bench /usr/share/parex/configs/sciroc/plan-3.plan /usr/share/parex/configs/dds/env.sh \
         /usr/share/doc/parex/copyright; do
  grep -qx "$f" "$work/runtime.list" || fail "parex does not hold $f"
done
grep -q '^/usr/lib/.*libparex_agents\.so\.[0-9]' "$work/runtime.list" || fail "parex does not hold libparex_agents.so.VERSION"
for f in /usr/lib/python3/dist-packages/parex/__init__.py /usr/lib/python3/dist-packages/parex/plan.py; do
  grep -qx "$f" "$work/runtime.list" || fail "parex does not hold $f"
done
grep -q '^/usr/lib/python3/dist-packages/parex/_parex\.cpython-3[0-9]*-.*\.so$' "$work/runtime.list" || fail "parex does not hold the Python module's native part"
grep -q 'python3 (>= 3' <<<"$(dpkg-deb -f "$runtime" Recommends)" || fail "parex does not recommend the python3 its module is built for"
for f in /usr/include/parex/agents/agent.hpp /usr/lib/cmake/parex/parexConfig.cmake /usr/share/doc/parex-dev/copyright; do
  grep -qx "$f" "$work/dev.list" || fail "parex-dev does not hold $f"
done
grep -q '^/usr/include/' "$work/runtime.list" && fail "parex holds headers (they belong to parex-dev)"

dpkg-deb -x "$runtime" "$work/root"
for p in "$work"/root/usr/bin/*; do
  "$p" --help >/dev/null 2>&1 || fail "$(basename "$p") --help fails from the unpacked package"
done
# The module from the unpacked tree: its native part finds the unpacked libraries (RPATH).
PYTHONPATH="$work/root/usr/lib/python3/dist-packages" python3 -c 'import parex; print("python: import parex", parex.__version__)' ||
  fail "import parex fails from the unpacked package"
echo "package: both packages hold what they should, and the programs start"
