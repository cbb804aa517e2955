#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite through ctest.
# VFKIT_ASAN=1 also builds and runs it under ASan + UBSan (tools/test_asan.sh, build-asan/):
# opt-in, because on the 2-core CI machine the sanitized build does not fit the time budget
# next to the release build.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/build.sh"
ctest --test-dir "$root/build" --output-on-failure -j2 "$@"
if [[ "${VFKIT_ASAN:-0}" == 1 ]]; then
  "$root/tools/test_asan.sh" "$@"
fi
