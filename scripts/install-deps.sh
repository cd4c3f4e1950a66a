#!/usr/bin/env bash
# Installs the Debian 12 packages oscillon needs, only when some are missing (needs root).
set -euo pipefail
packages=(
  build-essential cmake pkg-config git
  libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev libpcg-cpp-dev
  libhdf5-dev libfftw3-dev libpng-dev libgtest-dev
  openmpi-bin libopenmpi-dev
  python3 python3-dev python3-numpy python3-matplotlib python3-h5py python3-gsd
  python3-pybind11 python3-pytest
  ffmpeg
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
