#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz; clang 14, AddressSanitizer + UndefinedBehaviorSanitizer)
# into ${FUZZ_BUILD_DIR:-build-fuzz} and runs them:
#   deploy/fuzz.sh                 the suite's bounded runs (ctest -L fuzz; fixed seed,
#                                  QUAD_FUZZ_RUNS iterations per target from the committed seeds)
#   FUZZ_SECONDS=600 deploy/fuzz.sh [target...]
#                                  a longer campaign: each target (default: all) for that many
#                                  seconds, new inputs kept in build-fuzz/corpus/<target>/
# A crash leaves its reproducer (crash-<sha1>) in the working directory; rerun one input with
#   build-fuzz/tests/fuzz/<target> <file>
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-$root/build-fuzz}"
CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Fuzz \
  -DQUAD_FASTDDS_PREFIX="${QUAD_FASTDDS_PREFIX-/opt/quad-fastdds}" ${CMAKE_ARGS:-}
cmake --build "$build" -j "$(nproc)" --target quad_fuzzers

if [ -z "${FUZZ_SECONDS:-}" ]; then
  ctest --test-dir "$build" -L fuzz --output-on-failure -j "$(nproc)"
  exit 0
fi
targets=("$@")
if [ "${#targets[@]}" -eq 0 ]; then
  targets=(fuzz_system_config fuzz_experiment_config fuzz_campaign_config fuzz_runlog_reader
           fuzz_swap_request fuzz_topic_types)
fi
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  echo "== $t for ${FUZZ_SECONDS} s"
  "$build/tests/fuzz/$t" -max_total_time="$FUZZ_SECONDS" -max_len=4096 -rss_limit_mb=2048 \
    -timeout=10 -print_final_stats=1 "$corpus" "$root/tests/fuzz/corpus/$t"
done
