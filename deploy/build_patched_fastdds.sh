#!/usr/bin/env bash
# Builds the installed Debian Fast DDS (libfastrtps2.9) from its Debian source with the patches of
# deploy/fastdds_patches/ and installs only the shared library into PREFIX/lib. deploy/install_deps.sh
# runs it (PREFIX /opt/quad-fastdds); CMake gives every binary of the project a RUNPATH to it
# (docs/security.md, Patched Fast DDS).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
patch_dir="$root/deploy/fastdds_patches"

usage() {
  cat <<EOF
usage: $(basename "$0") [--help] [--tsan] PREFIX
       $(basename "$0") --stamp     print what PREFIX/lib/PATCHES of a build now would hold

Gets the Debian source of the installed libfastrtps2.9 (apt-get source, version pinned to the
installed one), applies deploy/fastdds_patches/*.patch, configures it as Debian's debian/rules does
(SECURITY=ON, C++17, no documentation or tests), builds only the library target (fastrtps) and
copies libfastrtps.so.* into PREFIX/lib, with PREFIX/lib/PATCHES naming the version and the
patches (name and sha256). A build of this project configured with -DQUAD_FASTDDS_PREFIX=PREFIX
(default /opt/quad-fastdds) loads it; another program can with LD_LIBRARY_PATH=PREFIX/lib.

--tsan builds the library instrumented for ThreadSanitizer instead (-O1 -g1 -fsanitize=thread, no
Debian hardening flags), for the TSan stage of deploy/test.sh to load with TSAN_FASTDDS=PREFIX:
ThreadSanitizer then sees the library's own atomics and locks (docs/testing.md). Use another
PREFIX than the optimised library's (e.g. /opt/quad-fastdds-tsan); about 13 min of CPU.

Needs: a deb-src entry for the installed suites (e.g. /etc/apt/sources.list.d/debian-src.sources
with "Types: deb-src" for bookworm, bookworm-updates and bookworm-security), dpkg-dev, cmake, g++,
patch and Debian's build dependencies of fastdds (listed when missing).

Environment: WORK_DIR (source and build tree; default PREFIX/src), JOBS (default 2), NICE (nice
level of the build; default 10). ccache is used when it is installed. The build takes about
7-12 min of 2 cores (docs/security.md, Patched Fast DDS).
EOF
}

die() { echo "build_patched_fastdds: $*" >&2; exit 1; }

# What a build from the current patches records in PREFIX/lib/PATCHES (install_deps.sh compares).
stamp() {
  echo "libfastrtps2.9 $(dpkg-query -W -f='${Version}' libfastrtps2.9 2>/dev/null || echo none)"
  (cd "$patch_dir" && sha256sum -- *.patch)
}

tsan=0
if [ "${1:-}" = "--tsan" ]; then
  tsan=1
  shift
fi
case "${1:-}" in
  -h | --help) usage; exit 0 ;;
  --stamp) stamp; exit 0 ;;
  "") usage >&2; die "PREFIX missing" ;;
  -*) usage >&2; die "unknown option '$1'" ;;
esac
[ $# -eq 1 ] || { usage >&2; die "exactly one PREFIX expected, got $#"; }
mkdir -p "$1" || die "cannot create PREFIX '$1'"
prefix="$(cd "$1" && pwd)"
work="${WORK_DIR:-$prefix/src}"
jobs="${JOBS:-2}"
nice_level="${NICE:-10}"
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "JOBS must be a positive integer, got '$jobs'"
[[ "$nice_level" =~ ^-?[0-9]+$ ]] || die "NICE must be an integer, got '$nice_level'"

version="$(dpkg-query -W -f='${Version}' libfastrtps2.9 2>/dev/null)" ||
  die "libfastrtps2.9 is not installed (deploy/install_deps.sh installs it)"
[ -n "$version" ] || die "libfastrtps2.9 is not installed (deploy/install_deps.sh installs it)"

missing=()
for p in dpkg-dev cmake g++ patch libasio-dev libboost-dev libfastcdr-dev libfoonathan-memory-dev \
  libsqlite3-dev libssl-dev libtinyxml2-dev nlohmann-json3-dev tao-pegtl-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] || die "missing packages: ${missing[*]} (apt-get install ${missing[*]})"

shopt -s nullglob
patches=("$patch_dir"/*.patch)
[ ${#patches[@]} -gt 0 ] || die "no patch in $patch_dir"

mkdir -p "$work"
src="$(find "$work" -maxdepth 1 -type d -name 'fastdds-*' | head -1)"
if [ -z "$src" ]; then
  echo "== apt-get source libfastrtps2.9=$version into $work"
  (cd "$work" && apt-get source "libfastrtps2.9=$version") ||
    die "apt-get source libfastrtps2.9=$version failed: add a deb-src entry for the installed suites (see --help) and run apt-get update"
  src="$(find "$work" -maxdepth 1 -type d -name 'fastdds-*' | head -1)"
  [ -n "$src" ] || die "apt-get source left no fastdds-* directory in $work"
  for p in "${patches[@]}"; do
    echo "== patch $(basename "$p")"
    patch -d "$src" -p1 --forward --dry-run <"$p" >/dev/null ||
      die "$(basename "$p") does not apply to $(basename "$src") (made for 2.9.1+ds-1+deb12u2)"
    patch -d "$src" -p1 --forward <"$p" >/dev/null
  done
else
  echo "== using $src (patched when it was fetched; delete it to fetch again)"
  for p in "${patches[@]}"; do
    patch -d "$src" -p1 -R --dry-run <"$p" >/dev/null ||
      die "$src does not carry $(basename "$p"): delete $src and run again"
  done
fi

launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
build="$work/build"
# As debian/rules: dh_auto_configure's cmake options and Debian's build flags for its
# DEB_BUILD_MAINT_OPTIONS, without -g (no debug information: a shorter build).
export DEB_BUILD_MAINT_OPTIONS="hardening=+all reproducible=+all future=+lfs"
cxxflags="$(cd "$src" && dpkg-buildflags --get CPPFLAGS) $(cd "$src" && dpkg-buildflags --get CXXFLAGS)"
cxxflags="$(echo "$cxxflags" | sed -E 's/(^| )-g( |$)/ /') -fvisibility-inlines-hidden"
ldflags="$(cd "$src" && dpkg-buildflags --get LDFLAGS)"
if [ "$tsan" = 1 ]; then
  build="$work/build-tsan"
  cxxflags="-O1 -g1 -fsanitize=thread -fvisibility-inlines-hidden"
  ldflags="-fsanitize=thread"
fi
echo "== configure $build"
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=None "${launcher[@]}" \
  "-DCMAKE_CXX_FLAGS=$cxxflags" "-DCMAKE_SHARED_LINKER_FLAGS=$ldflags" \
  -DCMAKE_INSTALL_PREFIX="$prefix" -DLIB_INSTALL_DIR="$prefix/lib" -DSECURITY=ON \
  -DBUILD_DOCUMENTATION=OFF -DEPROSIMA_BUILD_TESTS=OFF -DCMAKE_SKIP_RPATH=ON -DFORCE_CXX=17 \
  >"$work/configure.log" 2>&1 || die "cmake configure failed (see $work/configure.log)"
echo "== build target fastrtps (-j$jobs, nice $nice_level; log $work/build.log)"
nice -n "$nice_level" cmake --build "$build" --target fastrtps -j"$jobs" >"$work/build.log" 2>&1 ||
  die "build failed (see $work/build.log)"

lib="$(find "$build/src/cpp" -maxdepth 1 -name 'libfastrtps.so.*.*.*' -type f | head -1)"
[ -n "$lib" ] || die "no libfastrtps.so.X.Y.Z in $build/src/cpp"
mkdir -p "$prefix/lib"
cp -a "$build"/src/cpp/libfastrtps.so* "$prefix/lib/"
"$root/deploy/build_patched_fastdds.sh" --stamp >"$prefix/lib/PATCHES"
echo "== installed $(basename "$lib") (libfastrtps2.9 $version with ${#patches[@]} patch(es)) in $prefix/lib"
echo "use: LD_LIBRARY_PATH=$prefix/lib <service>   (check: grep libfastrtps /proc/<pid>/maps)"
