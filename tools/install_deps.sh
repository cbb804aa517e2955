#!/usr/bin/env bash
# Installs the Debian packages vfkit builds and tests with, if any is missing, and the npm
# packages of the page of `vfkit view` (tools/view/web, pinned by its package-lock.json).
# Idempotent and quiet when everything is there. Needs root (or sudo) only when a Debian
# package must be installed.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libnlopt-cxx-dev libboost-dev libboost-filesystem-dev nlohmann-json3-dev
  libspdlog-dev libgtest-dev libgmock-dev libbenchmark-dev
  liburdfdom-dev liborocos-kdl-dev coinor-libipopt-dev
  python3 python3-matplotlib python3-numpy python3-dev python3-pytest pybind11-dev
  clang libclang-rt-14-dev  # tools/fuzz.sh: clang++ and libFuzzer's runtime
)
# Extra packages a caller needs (VFKIT_EXTRA_PACKAGES="pkg ...").
if [[ -n "${VFKIT_EXTRA_PACKAGES:-}" ]]; then
  read -r -a extra <<<"${VFKIT_EXTRA_PACKAGES}"
  packages+=("${extra[@]}")
fi

# Node.js and npm: the machine's if it has them (they may come from elsewhere than Debian).
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [[ ${#missing[@]} -gt 0 ]]; then
  echo "vfkit: installing missing packages: ${missing[*]}" >&2
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then
    command -v sudo >/dev/null || { echo "vfkit: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
    sudo=(sudo)
  fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# three.js, esbuild and playwright-core, exactly as the lock file says, when node_modules is
# missing or older than the lock file.
web="$root/tools/view/web"
if [[ ! -f "$web/node_modules/.package-lock.json" || "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]]; then
  echo "vfkit: installing the npm packages of tools/view/web (npm ci)" >&2
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi
