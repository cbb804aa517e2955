#!/usr/bin/env bash
# Builds the `asan` preset (AddressSanitizer + UndefinedBehaviorSanitizer, RelWithDebInfo, into
# build-asan/) and runs the whole test suite under it. Any finding aborts its test (the preset
# sets halt_on_error / abort_on_error). Under ASan the allocation counter of tests/support sees
# operator new only (malloc belongs to the sanitizer runtime), which is still every allocation
# Eigen and the standard containers make. Extra arguments go to ctest (e.g. -R controller).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/install_deps.sh"
cd "$root"
cmake --preset asan >/dev/null
cmake --build --preset asan
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
ctest --test-dir "$root/build-asan" --output-on-failure -j2 "$@"
