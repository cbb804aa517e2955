#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (ASan + UBSan, into build-fuzz/) and runs
# each for SECONDS_PER_TARGET seconds (default 60), starting from its seed corpus
# tests/fuzz/corpus/<target>/ (new inputs go to build-fuzz/corpus/<target>/, which is not
# committed). A crash, sanitizer report, failed check, hang (> 10 s) or allocation beyond
# 2 GiB is saved as tests/fuzz/regressions/<target>/crash-* (or timeout-*, oom-*): commit it,
# and the normal build's ctest replays it forever (`ctest -L fuzz`). Exits 1 if any target
# found something. Prints one line per target: seconds, executions, findings.
#
#   tools/fuzz.sh            # 60 s per target
#   tools/fuzz.sh 600        # longer
#   VFKIT_FUZZ_TARGETS="qp_solver" tools/fuzz.sh 30
#   VFKIT_FUZZ_TARGETS=nonlinear tools/fuzz.sh 120
#   VFKIT_FUZZ_SEED=1 tools/fuzz.sh 30   # libFuzzer's -seed: the same inputs in the same order
#                                        # from a clean clone (CI), a prefix on a slower machine
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-60}
targets=(${VFKIT_FUZZ_TARGETS:-assembly qp_dump qp_solver nonlinear protocol})
"$root/tools/install_deps.sh"
cd "$root"
build=build-fuzz
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG -gline-tables-only" -DVFKIT_FUZZ=ON \
  -DVFKIT_BUILD_TESTS=OFF -DVFKIT_BUILD_BENCHMARKS=OFF -DVFKIT_WERROR=ON >/dev/null
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
status=0
summary=()
for t in "${targets[@]}"; do
  work="$build/corpus/$t"
  regressions="tests/fuzz/regressions/$t"
  mkdir -p "$work" "$regressions"
  dict=()
  [[ -f "tests/fuzz/$t.dict" ]] && dict=("-dict=tests/fuzz/$t.dict")
  seed=()
  [[ -n "${VFKIT_FUZZ_SEED:-}" ]] && seed=("-seed=$VFKIT_FUZZ_SEED")
  before=$(find "$regressions" -type f ! -name README.md | wc -l)
  log="$build/fuzz_$t.log"
  echo "fuzz: $t for ${seconds} s (log: $log)"
  set +e
  nice -n 10 "$build/bin/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$regressions/" "${dict[@]}" "${seed[@]}" \
    "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  set -e
  after=$(find "$regressions" -type f ! -name README.md | wc -l)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  found=$((after - before))
  if [[ $rc -ne 0 ]]; then
    status=1
    [[ $found -eq 0 ]] && found=1
    echo "fuzz: $t FAILED (exit $rc), see $log:" >&2
    grep -m 5 -E "ERROR|fuzz check failed|runtime error|Test unit written" "$log" >&2 || true
  fi
  summary+=("$(printf '%-10s %6s s %12s executions %3d findings' "$t" "$seconds" "${execs:-?}" "$found")")
done
printf 'fuzz: %s\n' "${summary[@]}"
exit $status
