#!/usr/bin/env bash
# End-to-end test of the installed SDK (ctest label "sdk"):
#  1. install the build tree into a temporary prefix;
#  2. configure, build and test docs/examples/stay_inside_cylinder with only that prefix;
#  3. load it through VFKIT_PLUGIN_PATH: `vfkit plugins --json`, `vfkit validate`, `vfkit step`;
#  4. `vfkit new primitive|solver|robot`: build each skeleton against the prefix, run its test,
#     and run its fixture.json with `vfkit step`.
#  5. if the Python module was built and PYTHON is given: import it from the prefix and step the
#     out-of-tree plugin's fixture.
# usage: sdk_test.sh SOURCE_DIR BUILD_DIR [PYTHON]
set -euo pipefail
src=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/vfkit_sdk_test.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
python=${3:-}
jobs=${VFKIT_SDK_TEST_JOBS:-2}

fail() { echo "sdk_test: FAIL: $*" >&2; exit 1; }
step() { echo "== $*"; }

# Nothing from the environment may help the example find vfkit or its plugins.
unset VFKIT_PLUGIN_PATH vfkit_DIR CMAKE_PREFIX_PATH

step "install into $prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for f in bin/vfkit include/vfkit/sdk/plugin.h include/vfkit/client.h include/vfkit/protocol.h \
         lib/cmake/vfkit/vfkitConfig.cmake \
         lib/cmake/vfkit/vfkitConfigVersion.cmake lib/cmake/vfkit/vfkitTargets.cmake \
         lib/cmake/vfkit/vfkit_add_plugin.cmake lib/vfkit/plugins/vfkit_solver_qp.so \
         lib/cmake/vfkit/vfkitTestingTargets.cmake lib/libvfkit_testing.a \
         include/vfkit/testing/primitive_checks.h include/vfkit/testing/conformance_suite.h \
         include/vfkit/sim/runner.h share/vfkit/maros_meszaros/HS21.json; do
  [[ -e "$prefix/$f" ]] || fail "installed tree lacks $f"
done
ls "$prefix"/lib/libvfkit_core.so* > /dev/null || fail "installed tree lacks libvfkit_core.so"
ls "$prefix"/lib/libvfkit_client.so* > /dev/null || fail "installed tree lacks libvfkit_client.so"
ls "$prefix"/lib/libvfkit_sim.so* > /dev/null || fail "installed tree lacks libvfkit_sim.so"
if grep -rq "$src/core/src" "$prefix/include" "$prefix/lib/cmake"; then
  fail "installed headers or package refer to core/src"
fi
vfkit="$prefix/bin/vfkit"

# configure_build_test NAME SOURCE: builds SOURCE against the prefix only, runs its ctest.
configure_build_test() {
  local name=$1 source=$2 out="$work/build_$1"
  cmake -S "$source" -B "$out" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_CXX_FLAGS="-Wall -Wextra -Wpedantic -Werror" > "$out.configure.log" 2>&1 ||
    { cat "$out.configure.log"; fail "$name: configure"; }
  cmake --build "$out" -j "$jobs" > "$out.build.log" 2>&1 || { cat "$out.build.log"; fail "$name: build"; }
  ctest --test-dir "$out" --output-on-failure > "$out.ctest.log" 2>&1 ||
    { cat "$out.ctest.log"; fail "$name: its test"; }
  grep -q "100% tests passed" "$out.ctest.log" || { cat "$out.ctest.log"; fail "$name: no test ran"; }
}

# check_loads NAME KIND PLUGIN_DIR FIXTURE: the plugin is listed, the fixture validates and steps.
check_loads() {
  local name=$1 kind=$2 dir=$3 fixture=$4
  VFKIT_PLUGIN_PATH="$dir" "$vfkit" plugins --json > "$work/plugins_$name.json"
  python3 - "$work/plugins_$name.json" "$name" "$kind" <<'PY' || fail "$name: not listed by vfkit plugins --json"
import json, sys
plugins = json.load(open(sys.argv[1]))["plugins"]
hits = [p for p in plugins if p["name"] == sys.argv[2]]
assert len(hits) == 1, hits
assert hits[0]["kind"] == sys.argv[3], hits[0]
assert hits[0]["abi_version"] >= 1, hits[0]
assert hits[0]["parameters"], hits[0]
PY
  VFKIT_PLUGIN_PATH="$dir" "$vfkit" validate "$fixture" > "$work/validate_$name.log" 2>&1 ||
    { cat "$work/validate_$name.log"; fail "$name: vfkit validate $fixture"; }
  local rc=0
  VFKIT_PLUGIN_PATH="$dir" "$vfkit" step "$fixture" --input 1,0.5,0,0,0,0 > "$work/step_$name.json" || rc=$?
  [[ $rc -eq 0 ]] || { cat "$work/step_$name.json"; fail "$name: vfkit step exit $rc"; }
  python3 - "$work/step_$name.json" <<'PY' || fail "$name: vfkit step status"
import json, sys
out = json.load(open(sys.argv[1]))
assert out["status"] == "ok", out["status"]
assert any(abs(v) > 0 for v in out["dq"]), out["dq"]
PY
  # Without the folder on the path the plugin is unknown: the test above did load it.
  if "$vfkit" validate "$fixture" > /dev/null 2>&1; then fail "$name: validates without its folder"; fi
}

step "out-of-tree example docs/examples/stay_inside_cylinder"
configure_build_test stay_inside_cylinder "$src/docs/examples/stay_inside_cylinder"
check_loads stay_inside_cylinder primitive "$work/build_stay_inside_cylinder/lib/vfkit/plugins" \
            "$src/tests/sdk/cylinder_fixture.json"
step "vfkit run and vfkit bench with the out-of-tree primitive"
export VFKIT_PLUGIN_PATH="$work/build_stay_inside_cylinder/lib/vfkit/plugins"
"$vfkit" run "$src/tests/sdk/cylinder_fixture.json" --out "$work/run" --quiet > "$work/run.log" 2>&1 ||
  { cat "$work/run.log"; fail "vfkit run with stay_inside_cylinder"; }
python3 - "$work/run/summary.json" <<'PY' || fail "vfkit run summary"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["cycles"] == 50 and s["failures"] == 0 and s["hard_violations"] == 0, s
assert [f["primitive"] for f in s["fixtures"]] == ["stay_inside_cylinder"], s["fixtures"]
PY
"$vfkit" bench "$src/tests/sdk/cylinder_fixture.json" --solvers qp --hyperplanes 8 --cycles 20 \
  > "$work/bench.log" 2>&1 || { cat "$work/bench.log"; fail "vfkit bench with stay_inside_cylinder"; }
unset VFKIT_PLUGIN_PATH

step "out-of-tree robot driver docs/examples/serve_client (vfkit::client) against vfkit serve"
cmake -S "$src/docs/examples/serve_client" -B "$work/build_serve_client" -DCMAKE_PREFIX_PATH="$prefix" \
      -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="-Wall -Wextra -Wpedantic -Werror" \
      > "$work/serve_client.log" 2>&1 &&
  cmake --build "$work/build_serve_client" -j "$jobs" >> "$work/serve_client.log" 2>&1 ||
  { cat "$work/serve_client.log"; fail "serve_client: build"; }
"$vfkit" serve "$src/configs/port_and_path.json" --bind 127.0.0.1:0 --late-factor 1e6 \
  --timeout-periods 5000 --duration 60 > "$work/serve.out" 2> "$work/serve.err" &
serve_pid=$!
for _ in $(seq 100); do grep -q "listening on" "$work/serve.out" && break; sleep 0.1; done
port=$(sed -n 's/.*listening on 127.0.0.1:\([0-9]*\).*/\1/p' "$work/serve.out")
[[ -n "$port" ]] || { kill "$serve_pid"; cat "$work/serve.err"; fail "vfkit serve did not start"; }
q0=$(python3 -c "import json,sys; print(','.join(map(str, json.load(open(sys.argv[1]))['robot']['q0'])))" \
     "$src/configs/port_and_path.json")
"$work/build_serve_client/kinematic_robot" "127.0.0.1:$port" 200 "$q0" > "$work/robot.log" 2>&1 ||
  { kill "$serve_pid"; cat "$work/robot.log"; fail "serve_client: the robot's cycles"; }
kill "$serve_pid"; wait "$serve_pid" || true

for kind in primitive solver robot; do
  name="my_new_$kind"
  step "vfkit new $kind $name"
  "$vfkit" new "$kind" "$name" "$work/$name" > /dev/null
  configure_build_test "$name" "$work/$name"
  check_loads "$name" "$kind" "$work/build_$name/lib/vfkit/plugins" "$work/$name/fixture.json"
done

if [[ -n "$python" ]] && ls "$prefix"/lib/python3/dist-packages/vfkit*.so > /dev/null 2>&1; then
  step "python module from the prefix"
  PYTHONPATH="$prefix/lib/python3/dist-packages" \
  VFKIT_PLUGIN_PATH="$work/build_stay_inside_cylinder/lib/vfkit/plugins" \
    "$python" - "$src/tests/sdk/cylinder_fixture.json" "$prefix" <<'PY' || fail "python module from the prefix"
import os, sys
import numpy as np
import vfkit
assert os.path.realpath(vfkit.__file__).startswith(os.path.realpath(sys.argv[2])), vfkit.__file__
c = vfkit.Controller(sys.argv[1])
out = c.step(wrench=np.array([1.0, 0.5, 0, 0, 0, 0]))
assert out["status"] == "ok", out
assert [p["name"] for p in c.plugins()][1] == "stay_inside_cylinder"
PY
fi

step "vfkit new refuses a non-empty folder and a bad name"
rc=0; "$vfkit" new primitive my_new_primitive "$work/my_new_primitive" 2> "$work/err" || rc=$?
[[ $rc -eq 2 ]] && grep -q "not an empty folder" "$work/err" || fail "new into a non-empty folder: exit $rc"
rc=0; "$vfkit" new robot Bad-Name "$work/x" 2> "$work/err" || rc=$?
[[ $rc -eq 2 ]] && grep -q "NAME: expected a snake_case id" "$work/err" || fail "new with a bad name: exit $rc"

echo "sdk_test: ok"
