#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite through ctest (build/).
# Extra arguments go to ctest (e.g. -L fuzz, -LE long).
#   VFKIT_ASAN=1              then the whole suite again under ASan + UBSan (tools/test_asan.sh,
#                             build-asan/)
#   VFKIT_FUZZ_SECONDS=N      then every libFuzzer target for N seconds (tools/fuzz.sh N,
#                             build-fuzz/)
# CI (.ci/run) sets both.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# Debian's Chromium, for the browser tests of `vfkit view` (ctest label browser).
export VFKIT_EXTRA_PACKAGES="chromium ${VFKIT_EXTRA_PACKAGES:-}"
"$root/tools/build.sh"
ctest --test-dir "$root/build" --output-on-failure -j2 "$@"
if [[ "${VFKIT_ASAN:-0}" == 1 ]]; then
  "$root/tools/test_asan.sh" "$@"
fi
if [[ -n "${VFKIT_FUZZ_SECONDS:-}" ]]; then
  "$root/tools/fuzz.sh" "$VFKIT_FUZZ_SECONDS"
fi
