#!/usr/bin/env bash
# Latency benchmark (not a test): flies the system in real time at 1 kHz over loopback for
# DURATION_S (default 30) seconds, classic SDRE for the first half and modified for the second,
# and prints loop-latency p50/p99/max and solve-time p50/p99 per controller (from the monitor),
# deadline misses (each writer's own count on its own clock, and Fast DDS's count beside it,
# which is off both ways: services/runtime/deadline_counter.h), missed/late controls (from the plant)
# and the CPU use of each process.
# Targets on this machine: loop latency p50 <= 150 us, p99 <= 500 us, zero deadline misses, each
# service under 15 % of one core.
# Then measures the machine's own wake-up lateness for BASELINE_S (default 10) seconds
# (bench/wakeup_latency): a wake-up later than the deadline there is a miss no setting removes.
# Environment: as deploy/run_system.sh (SKIP_BUILD=1, QUAD_DDS_DOMAIN, OUT_DIR, CONFIG,
# BUILD_DIR), BASELINE_S.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
duration="${DURATION_S:-30}"
out="${OUT_DIR:-$root/results/bench}"
mkdir -p "$(dirname "$out")"
half=$(awk -v d="$duration" 'BEGIN { printf "%.1f", d / 2 }')
DURATION_S="$duration" SWAP_AT_S="$half" SWAP_BACK_AT_S=none OUT_DIR="$out" \
  "$root/deploy/run_system.sh" >"$out.console" 2>&1 || { cat "$out.console"; exit 1; }
# The machine's floor, measured right after the run with nothing else of ours running: how late
# a thread sleeping to 1 ms deadlines is woken (as the plant's loop thread is).
wakeup="${BUILD_DIR:-$root/build}/bench/wakeup_latency"
baseline_s="${BASELINE_S:-10}"
"$wakeup" --seconds "$baseline_s" >"$out/wakeup.out"

pick() { grep -E "^($2)=" "$1" | sed 's/=/ = /' || true; }
echo "== latency benchmark: ${duration} s at 1 kHz over loopback (outputs in $out)"
echo "-- monitor (loop latency on the plant's clock; solve time on the controller's)"
pick "$out/monitor.out" 'loop_latency_(p50|p99|max)_us_[a-z]+|solve_time_(p50|p99)_us_[a-z]+|deadline_misses|lost_samples|stale_controls|swap_events'
echo "-- plant (deadline_misses: state writer, on the plant's clock; dds_: as Fast DDS counts it)"
pick "$out/plant.out" 'cycles|controls_(on_time|late|missing|duplicate|rejected)|(dds_)?deadline_misses(_queued|_timer_late)?|state_gap_max_ms|overruns|failsafe_entries'
echo "-- controller (deadline_misses: control writer, on the controller's clock; dds_: Fast DDS's)"
pick "$out/controller.out" '(dds_)?deadline_misses|control_gap_max_ms'
echo "-- CPU per process [% of one core over the process's lifetime]"
for s in plant controller monitor; do
  echo "$s: $(grep -E '^cpu_percent_of_one_core=' "$out/$s.out" | cut -d= -f2) %"
done
echo "-- machine floor: ${baseline_s} s of 1 ms sleeps, nothing else of ours running"
pick "$out/wakeup.out" 'lateness_(p50|p99|max)_us|later_than_1_period|later_than_deadline(_queued|_timer_late)?'
