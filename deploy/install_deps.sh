#!/usr/bin/env bash
# Installs every system package this project builds, tests or runs with (Debian 12 bookworm), and
# builds the patched Fast DDS library the project runs with (deploy/build_patched_fastdds.sh, into
# QUAD_FASTDDS_PREFIX, default /opt/quad-fastdds; docs/security.md, Patched Fast DDS).
# deploy/build.sh passes the same QUAD_FASTDDS_PREFIX to CMake.
# Safe to re-run: apt-get only installs what is missing, and the library is built again only when
# the installed libfastrtps2.9 or deploy/fastdds_patches/ changed. Needs root (or sudo).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="${QUAD_FASTDDS_PREFIX-/opt/quad-fastdds}"  # set empty: Debian's library only

packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev
  libbenchmark-dev
  libslicot-dev  # SLICOT SB02MD, the reference CARE solver of bench/sdre_bench.cc (bench only)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  cyclonedds-dev cyclonedds-tools  # another vendor's reader of the topics (tests/tools/cyclone)
  # Building the patched libfastrtps (deploy/build_patched_fastdds.sh): Debian's build
  # dependencies of fastdds 2.9.1
  dpkg-dev patch libasio-dev libboost-dev libfoonathan-memory-dev libsqlite3-dev
  libtinyxml2-dev nlohmann-json3-dev tao-pegtl-dev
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

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

# apt-get source (the patched library) needs a deb-src entry.
update=0
if ! grep -rqsE '^(deb-src |Types:.*deb-src)' /etc/apt/sources.list /etc/apt/sources.list.d/; then
  echo "install_deps: adding Debian's bookworm sources (deb-src) for apt-get source"
  $SUDO tee /etc/apt/sources.list.d/quad-debian-src.sources >/dev/null <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb-src
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  update=1
fi

if [ "${#missing[@]}" -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages already installed"
else
  echo "install_deps: installing ${missing[*]}"
  $SUDO apt-get update -q
  update=0
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
if [ "$update" = 1 ]; then $SUDO apt-get update -q; fi

# The patched Fast DDS: built again when its PATCHES stamp differs from what a build now records.
want="$("$root/deploy/build_patched_fastdds.sh" --stamp)"
if [ -z "$prefix" ]; then
  echo "install_deps: QUAD_FASTDDS_PREFIX is empty: no patched Fast DDS (Debian's library only)"
elif [ -f "$prefix/lib/PATCHES" ] && [ "$(cat "$prefix/lib/PATCHES")" = "$want" ] &&
  [ -e "$prefix/lib/libfastrtps.so.2.9" ]; then
  echo "install_deps: patched Fast DDS already in $prefix/lib"
else
  echo "install_deps: building the patched Fast DDS into $prefix/lib (7-12 min on 2 cores)"
  $SUDO rm -rf "$prefix/src" "$prefix/lib"
  $SUDO env WORK_DIR="$prefix/src" NICE=0 "$root/deploy/build_patched_fastdds.sh" "$prefix"
  $SUDO rm -rf "$prefix/src"
fi
