#!/usr/bin/env bash
# Installs every Debian package selfloc needs, by name, with apt-get. Idempotent: when all packages are
# already present it does nothing (no network), otherwise it runs `apt-get update` once and installs.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config ninja-build
  libeigen3-dev libtbb-dev libflann-dev zlib1g-dev
  libpcl-dev libceres-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev libfmt-dev
  libopencv-dev opencv-doc
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  cyclonedds-dev cyclonedds-tools
  pybind11-dev python3-dev python3-numpy python3-matplotlib python3-grpcio python3-protobuf python3-pytest
  clang
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
