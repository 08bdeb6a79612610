#!/usr/bin/env bash
# Installs every system package this project builds, tests or runs with (Debian 12 bookworm).
# Safe to re-run: apt-get only installs what is missing. Needs root (or sudo).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libslicot-dev  # SLICOT SB02MD, the reference CARE solver of bench/sdre_bench.cc (bench only)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  openssl libssl-dev  # DDS-Security keystores (deploy/make_keystore.sh) and their check
  iproute2  # ip netns + veth: the two-host system test
  clang-14 libclang-rt-14-dev  # libFuzzer targets (deploy/fuzz.sh)
  python3 python3-matplotlib  # figures: deploy/plot.py (run with /usr/bin/python3)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
