#!/usr/bin/env bash
# The full test suite on a fresh Debian 12 machine: installs the dependencies, builds and runs
# every test with ctest: in the Release build (build/), in an AddressSanitizer +
# UndefinedBehaviorSanitizer build (build-asan/; SKIP_ASAN=1 skips it), the unit and process tests
# in a ThreadSanitizer build (build-tsan/; SKIP_TSAN=1), and the bounded libFuzzer runs
# (build-fuzz/, deploy/fuzz.sh; SKIP_FUZZ=1). Extra arguments go to the Release, ASan and TSan
# ctest runs (e.g. -L unit).
#
# No test is run again: a test that fails once fails the run, and is a bug to find
# (docs/testing.md, Flaky tests).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install_deps.sh"

# TSAN_FASTDDS (below) must hold a build of the current patches: checked before any stage runs.
if [ "${SKIP_TSAN:-0}" != "1" ] && [ -n "${TSAN_FASTDDS:-}" ] &&
  ! cmp -s "$TSAN_FASTDDS/lib/PATCHES" <("$root/deploy/build_patched_fastdds.sh" --stamp); then
  echo "test.sh: TSAN_FASTDDS=$TSAN_FASTDDS holds no Fast DDS built from the current patches" \
    "(build one: bash deploy/build_patched_fastdds.sh --tsan $TSAN_FASTDDS)" >&2
  exit 2
fi

run_ctest() {
  ctest --output-on-failure -j "$(nproc)" "$@"
}

"$root/deploy/build.sh"
run_ctest --test-dir "${BUILD_DIR:-$root/build}" --timeout 600 "$@"

if [ "${SKIP_ASAN:-0}" != "1" ]; then
  BUILD_DIR="${ASAN_BUILD_DIR:-$root/build-asan}" BUILD_TYPE=Asan "$root/deploy/build.sh"
  # No suppressions: every ASan, LSan and UBSan report is fatal.
  ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" \
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    run_ctest --test-dir "${ASAN_BUILD_DIR:-$root/build-asan}" --timeout 900 "$@"
fi

if [ "${SKIP_TSAN:-0}" != "1" ]; then
  BUILD_DIR="${TSAN_BUILD_DIR:-$root/build-tsan}" BUILD_TYPE=Tsan "$root/deploy/build.sh"
  # tests/tsan.supp: what ThreadSanitizer cannot see inside the uninstrumented Fast DDS, each
  # explained there (its timed locks it sees through tests/tsan/tsan_timed_locks.cc).
  # TSAN_FASTDDS=PREFIX loads a Fast DDS built for TSan instead (deploy/build_patched_fastdds.sh
  # --tsan PREFIX), with tests/tsan_instrumented.supp: TSan then sees inside the library too.
  # The whole-system tests (label dds) measure a real-time loop: TSan's slowdown would fail
  # their bounds, so TSan covers the unit and the services' process tests.
  supp="$root/tests/tsan.supp"
  lib_path="${LD_LIBRARY_PATH:-}"
  if [ -n "${TSAN_FASTDDS:-}" ]; then
    supp="$root/tests/tsan_instrumented.supp"
    lib_path="$TSAN_FASTDDS/lib${lib_path:+:$lib_path}"
  fi
  LD_LIBRARY_PATH="$lib_path" \
    TSAN_OPTIONS="suppressions=$supp halt_on_error=1 second_deadlock_stack=1" \
    run_ctest --test-dir "${TSAN_BUILD_DIR:-$root/build-tsan}" --timeout 900 -L "unit|process" "$@"
fi

if [ "${SKIP_FUZZ:-0}" != "1" ]; then
  "$root/deploy/fuzz.sh"
fi
