#!/usr/bin/env bash
# Builds the `asan` preset (AddressSanitizer + UndefinedBehaviorSanitizer, -O1 -g1, no
# benchmarks, no Python module, into build-asan/) and runs the whole test suite under it. Any
# finding aborts its test (halt_on_error / abort_on_error). Under ASan the allocation counter
# of tests/support sees operator new only (malloc belongs to the sanitizer runtime), which is
# still every allocation Eigen and the standard containers make. Extra arguments go to ctest
# (e.g. -R controller).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/install_deps.sh"
cd "$root"
cmake --preset asan >/dev/null
cmake --build --preset asan
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# The soak test's 10^6 cycles take a minute in the release build and ten times that here; the
# sanitized run checks the same loop for 10^5 cycles (VFKIT_SOAK_CYCLES overrides).
export VFKIT_SOAK_CYCLES="${VFKIT_SOAK_CYCLES:-100000}"
export VFKIT_PROPERTY_CYCLES="${VFKIT_PROPERTY_CYCLES:-20000}"
# sdk_test is left out: it installs this build and compiles the examples against it without
# sanitizer flags, and an uninstrumented program cannot load an ASan libvfkit_core ("ASan
# runtime does not come first"). It tests packaging, which the release suite covers.
ctest --test-dir "$root/build-asan" --output-on-failure -j2 -E '^sdk_test$' "$@"
