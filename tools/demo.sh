#!/usr/bin/env bash
# Installs what is missing, builds, and runs the paper's experiment on the default fixture
# assembly (configs/port_and_path.json, or the file given).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
"$root/tools/build.sh"
config=${1:-$root/configs/port_and_path.json}
out=${VFKIT_DEMO_OUT:-$root/build/demo}
"$root/build/bin/vfkit" validate "$config"
"$root/build/bin/vfkit" step "$config"
