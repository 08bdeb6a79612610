#!/usr/bin/env bash
# Configures and builds the project (Release, -O2) into ${BUILD_DIR:-build}.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
# QUAD_FASTDDS_PREFIX: the patched Fast DDS of deploy/install_deps.sh (empty: Debian's library).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" \
  -DQUAD_FASTDDS_PREFIX="${QUAD_FASTDDS_PREFIX-/opt/quad-fastdds}"
cmake --build "$build" -j "$(nproc)"
