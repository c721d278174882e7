#!/usr/bin/env bash
# Installs the Debian 12 packages concal needs (only those missing), then configures and builds
# into build/. Used by quickstart.sh and test.sh; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake g++ make pkg-config
          libeigen3-dev libceres-dev libnlopt-cxx-dev libcli11-dev libfmt-dev
          libgtest-dev libgmock-dev nlohmann-json3-dev libtomlplusplus-dev libboost-dev
          libplplot-dev plplot-driver-cairo libpugixml-dev libqhull-dev)
# The test command also wants a headless browser, for the report's test (it skips without one).
read -r -a extra <<< "${CONCAL_EXTRA_PACKAGES:-}"
packages+=("${extra[@]}")
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "concal setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# CUDA is compiled when nvcc is present (CONCAL_CUDA=AUTO); nothing here needs a GPU to run.
if ! command -v nvcc >/dev/null 2>&1 && [ -x /usr/local/cuda/bin/nvcc ]; then
  export PATH="/usr/local/cuda/bin:$PATH"
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release ${CONCAL_CMAKE_ARGS:-} >/dev/null
cmake --build build -j"$(nproc)"
