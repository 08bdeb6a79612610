#!/usr/bin/env bash
# Latency benchmark (not a test): flies the system in real time at 1 kHz over loopback for
# DURATION_S (default 30) seconds, classic SDRE for the first half and modified for the second,
# and prints loop-latency p50/p99/max and solve-time p50/p99 per controller (from the monitor),
# deadline misses, missed/late controls (from the plant) and the CPU use of each process.
# Targets on this machine: loop latency p50 <= 150 us, p99 <= 500 us, zero deadline misses, each
# service under 15 % of one core.
# Environment: as deploy/run_system.sh (SKIP_BUILD=1, QUAD_DDS_DOMAIN, OUT_DIR, CONFIG).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration="${DURATION_S:-30}"
out="${OUT_DIR:-$root/results/bench}"
mkdir -p "$(dirname "$out")"
half=$(awk -v d="$duration" 'BEGIN { printf "%.1f", d / 2 }')
DURATION_S="$duration" SWAP_AT_S="$half" SWAP_BACK_AT_S=none OUT_DIR="$out" \
  "$root/deploy/run_system.sh" >"$out.console" 2>&1 || { cat "$out.console"; exit 1; }

pick() { grep -E "^($2)=" "$1" | sed 's/=/ = /' || true; }
echo "== latency benchmark: ${duration} s at 1 kHz over loopback (outputs in $out)"
echo "-- monitor (loop latency on the plant's clock; solve time on the controller's)"
pick "$out/monitor.out" 'loop_latency_(p50|p99|max)_us_[a-z]+|solve_time_(p50|p99)_us_[a-z]+|deadline_misses|lost_samples|stale_controls|swap_events'
echo "-- plant"
pick "$out/plant.out" 'cycles|controls_(on_time|late|missing|duplicate|rejected)|deadline_misses|overruns|failsafe_entries'
echo "-- CPU per process [% of one core over the process's lifetime]"
for s in plant controller monitor; do
  echo "$s: $(grep -E '^cpu_percent_of_one_core=' "$out/$s.out" | cut -d= -f2) %"
done
