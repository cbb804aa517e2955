#!/usr/bin/env bash
# Configures and builds vfkit into build/ (Release, warnings are errors), installing missing
# packages first. Extra arguments go to the CMake configure step.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/install_deps.sh"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DVFKIT_WERROR=ON "$@" >/dev/null
cmake --build "$root/build" -j2
