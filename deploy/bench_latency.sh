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
#
# Security comparison: with MODES set (e.g. MODES="secure insecure"), flies ROUNDS (default 3)
# rounds, each flying every mode of MODES once in that order (secure, insecure, secure, ...: the
# shared machine's load falls on each mode alike), with DURATION_S (default 10 here) per run,
# and prints for each run the plant's loop latency p50/p99 (every cycle, both laws) and the CPU
# of each service, then per mode the median over its rounds and, with both modes, the ratio
# secure / insecure of the median p50 (target <= 1.5). A mode is one of deploy/security_mode.sh:
# secure (the keystore of $QUAD_DDS_KEYSTORE, else OUT_DIR/keystore, created once with
# deploy/make_keystore.sh), secure-sign / secure-none (RTPS messages authenticated only / not
# protected: KEYSTORE_PROTECTION of make_keystore.sh), insecure (QUAD_DDS_INSECURE=1) or
# default (the services' default); each secure-* mode is also compared with insecure.
# Outputs in OUT_DIR/<mode>.<round>/; the machine floor is measured once, after the last run.
#
# Environment: as deploy/run_system.sh (SKIP_BUILD=1, QUAD_DDS_DOMAIN, OUT_DIR, CONFIG,
# BUILD_DIR), BASELINE_S, MODES, ROUNDS.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
modes="${MODES:-}"
rounds="${ROUNDS:-3}"
if [ -n "$modes" ]; then duration="${DURATION_S:-10}"; else duration="${DURATION_S:-30}"; fi
out="${OUT_DIR:-$root/results/bench}"
wakeup="${BUILD_DIR:-$root/build}/bench/wakeup_latency"
baseline_s="${BASELINE_S:-10}"
half=$(awk -v d="$duration" 'BEGIN { printf "%.1f", d / 2 }')

pick() { grep -E "^($2)=" "$1" | sed 's/=/ = /' || true; }
# v KEY FILE: the value of KEY in a key=value summary, "-" when absent.
v() { local x; x="$(grep -E "^$1=" "$2" 2>/dev/null | tail -1 | cut -d= -f2)" || true; echo "${x:--}"; }
# fly DIR: one run of deploy/run_system.sh with its outputs in DIR (console in DIR.console).
fly() {
  mkdir -p "$(dirname "$1")"
  DURATION_S="$duration" SWAP_AT_S="$half" SWAP_BACK_AT_S=none OUT_DIR="$1" \
    "$root/deploy/run_system.sh" >"$1.console" 2>&1 || { cat "$1.console"; return 1; }
}
# floor FILE: the machine's floor, measured right after the runs with nothing else of ours
# running: how late a thread sleeping to 1 ms deadlines is woken (as the plant's loop thread is).
floor() {
  "$wakeup" --seconds "$baseline_s" >"$1"
  echo "-- machine floor: ${baseline_s} s of 1 ms sleeps, nothing else of ours running"
  pick "$1" 'lateness_(p50|p99|max)_us|later_than_1_period|later_than_deadline(_queued|_timer_late)?'
}

if [ -z "$modes" ]; then
  fly "$out"
  echo "== latency benchmark: ${duration} s at 1 kHz over loopback (outputs in $out)"
  echo "-- monitor (loop latency on the plant's clock; solve time on the controller's)"
  pick "$out/monitor.out" 'loop_latency_(p50|p99|max)_us_[a-z]+|solve_time_(p50|p99)_us_[a-z]+|deadline_misses|lost_samples|stale_controls|swap_events'
  echo "-- plant (deadline_misses: state writer, on the plant's clock; dds_: as Fast DDS counts it)"
  pick "$out/plant.out" 'cycles|controls_(on_time|late|missing|duplicate|rejected)|(dds_)?deadline_misses(_queued|_timer_late)?|state_gap_max_ms|overruns|failsafe_entries'
  echo "-- controller (deadline_misses: control writer, on the controller's clock; dds_: Fast DDS's)"
  pick "$out/controller.out" '(dds_)?deadline_misses|control_gap_max_ms'
  echo "-- CPU per process [% of one core over the process's lifetime]"
  for s in plant controller monitor; do
    echo "$s: $(v cpu_percent_of_one_core "$out/$s.out") %"
  done
  floor "$out/wakeup.out"
  exit 0
fi

if ! [[ "$rounds" =~ ^[1-9][0-9]*$ ]]; then
  echo "bench_latency: ROUNDS '$rounds': allowed a whole number >= 1" >&2
  exit 2
fi
mkdir -p "$out"
# shellcheck source=deploy/security_mode.sh
source "$root/deploy/security_mode.sh"
for m in $modes; do
  case "$m" in secure | secure-sign | secure-none | insecure | default) ;; *)
    echo "bench_latency: MODES entry '$m': allowed secure, secure-sign, secure-none, insecure," \
      "default" >&2
    exit 2 ;;
  esac
done
echo "== security comparison: ${rounds} rounds of MODES=\"$modes\", ${duration} s each at 1 kHz over" \
     "loopback, classic then modified at ${half} s, DDS domain ${QUAD_DDS_DOMAIN:-0} (outputs in $out)"
table="$out/runs.txt"
: >"$table"
for r in $(seq 1 "$rounds"); do
  for m in $modes; do
    security_mode "$m" "$out/keystore" || exit 2
    dir="$out/$m.$r"
    rm -rf "$dir"
    fly "$dir"
    load="$(uptime | sed 's/.*load average: //')"
    p="$dir/plant.out"
    row=("$m" "$r" "$(v loop_latency_p50_us "$p")" "$(v loop_latency_p99_us "$p")"
         "$(v cpu_percent_of_one_core "$p")" "$(v cpu_percent_of_one_core "$dir/controller.out")"
         "$(v cpu_percent_of_one_core "$dir/monitor.out")" "$(v failsafe_entries "$p")"
         "$(v overruns "$p")")
    echo "${row[*]}" >>"$table"
    printf '%-11s round %s: loop latency p50 %8s  p99 %9s us;  CPU plant %5s  controller %5s  monitor %5s %%;  failsafe %s  overruns %s;  load average %s\n' \
      "${row[@]}" "$load"
  done
done
echo "-- median over the rounds, per mode"
median() {  # median MODE COLUMN
  awk -v m="$1" -v c="$2" '$1 == m && $c != "-" { print $c }' "$table" | sort -g |
    awk '{ x[NR] = $1 } END { if (NR == 0) print "-"; else if (NR % 2) print x[(NR + 1) / 2];
                              else printf "%.3f\n", (x[NR / 2] + x[NR / 2 + 1]) / 2 }'
}
seen=""
for m in $modes; do
  case " $seen " in *" $m "*) continue ;; esac
  seen="$seen $m"
  printf '%-11s loop latency p50 %8s  p99 %9s us;  CPU plant %5s  controller %5s  monitor %5s %%\n' \
    "$m" "$(median "$m" 3)" "$(median "$m" 4)" "$(median "$m" 5)" "$(median "$m" 6)" "$(median "$m" 7)"
done
i50="$(median insecure 3)"
for m in secure secure-sign secure-none; do
  s50="$(median "$m" 3)"
  if [ "$s50" != - ] && [ "$i50" != - ]; then
    awk -v s="$s50" -v i="$i50" -v m="$m" 'BEGIN { r = s / i; printf "%s / insecure loop latency p50: %.2f (target <= 1.5: %s)\n", m, r, (r <= 1.5) ? "met" : "NOT met" }'
  fi
done
floor "$out/wakeup.out"
