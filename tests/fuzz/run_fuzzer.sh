#!/usr/bin/env bash
# run_fuzzer.sh <fuzzer> <seed corpus dir> <runs>: a bounded, reproducible libFuzzer run (fixed
# seed) starting from the committed seeds. libFuzzer writes the inputs it finds into its first
# corpus directory: that is a temporary one, so the committed corpus is never modified. A crash
# leaves its reproducer in the current directory (crash-<sha1>) and fails the test.
set -euo pipefail
fuzzer="$1" seeds="$2" runs="$3"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
"$fuzzer" -seed=1 -runs="$runs" -max_len=4096 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 "$scratch" "$seeds"
