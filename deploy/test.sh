#!/usr/bin/env bash
# The full test suite on a fresh Debian 12 machine: installs the dependencies, builds and runs
# every test with ctest, first in the Release build (build/), then in an AddressSanitizer +
# UndefinedBehaviorSanitizer build (build-asan/; SKIP_ASAN=1 skips it). Extra arguments go to
# ctest (e.g. -L unit).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install_deps.sh"

"$root/deploy/build.sh"
ctest --test-dir "${BUILD_DIR:-$root/build}" --output-on-failure -j "$(nproc)" --timeout 600 "$@"

if [ "${SKIP_ASAN:-0}" != "1" ]; then
  BUILD_DIR="${ASAN_BUILD_DIR:-$root/build-asan}" BUILD_TYPE=Asan "$root/deploy/build.sh"
  # new_delete_type_mismatch=0: Debian's Fast DDS 2.9 (built with statistics) deletes its
  # StatisticsReaderImpl with the size of its base class (ASan reports it inside
  # libfastrtps at every DataReader deletion); everything else stays fatal.
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:new_delete_type_mismatch=0 \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "${ASAN_BUILD_DIR:-$root/build-asan}" --output-on-failure -j "$(nproc)" \
    --timeout 900 "$@"
fi
