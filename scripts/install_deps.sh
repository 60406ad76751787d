#!/usr/bin/env bash
# Installs the Debian 12 packages collinear needs, only those that are missing.
# Run as root (the quick start does: `make demo`, `make test`). Idempotent and quiet when all
# packages are present.
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libceres-dev libsuitesparse-dev libopencv-dev
  libaravis-dev aravis-tools aravis-tools-cli libusb-1.0-0-dev
  libgflags-dev libgoogle-glog-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  iproute2
)
missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "collinear: installing missing packages: ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "collinear: not root and no sudo; install these packages first: ${missing[*]}" >&2
    exit 1
  fi
else
  SUDO=
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
