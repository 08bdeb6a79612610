#!/usr/bin/env bash
# Where the deadline misses of deploy/bench_latency.sh come from (a measurement, not a test).
# Flies the system in real time as deploy/run_system.sh does for DURATION_S (default 25) s and,
# while it flies, for PROBE_S (default DURATION_S - 3: nearly the whole flight) s:
#  1. runs bench/wakeup_latency beside it (1 ms sleeps to absolute deadlines, as the plant's loop
#     thread does), which splits each wake-up later than the 5 ms deadline into "queued" (this
#     guest's scheduler ran something else) and "timer late" (the timer interrupt itself came
#     late: the thread was not even runnable);
#  2. as root with tracefs, records the scheduler, idle and timer-interrupt events of every CPU
#     and prints the guest-wide silences: stretches in which no CPU of this machine recorded
#     any event. The plant's timer is due every 1 ms while it flies, so a silence longer than
#     that is time in which no virtual CPU of this guest ran: the host did not run it.
# Then prints the deadline misses the plant and the controller counted over the whole flight.
# (The probe runs beside the system, so it adds a little load of its own: 1000 wake-ups a second.)
# The trace reader costs a few % of one core. Environment: as deploy/run_system.sh
# (SKIP_BUILD=1, BUILD_DIR, QUAD_DDS_DOMAIN, OUT_DIR), DURATION_S, PROBE_S.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
duration="${DURATION_S:-25}"
case "$duration" in
  '' | *[!0-9]*) echo "machine_stalls: DURATION_S must be whole seconds, got '$duration'" >&2; exit 2 ;;
esac
probe_s="${PROBE_S:-$((duration > 5 ? duration - 3 : 2))}"
out="${OUT_DIR:-$root/results/stalls}"
mkdir -p "$out"
tracefs=/sys/kernel/tracing
wanted="sched/sched_switch sched/sched_wakeup power/cpu_idle irq_vectors/local_timer_entry
        irq/irq_handler_entry irq/softirq_entry"
tracing=0
mounted=0
events=""
if [ "$(id -u)" = 0 ]; then
  if [ ! -e "$tracefs/trace_pipe" ] && mount -t tracefs nodev "$tracefs" 2>/dev/null; then
    mounted=1
  fi
  if [ -w "$tracefs/tracing_on" ]; then
    tracing=1
    for e in $wanted; do  # an event this kernel lacks (irq_vectors is x86 only) is skipped
      if [ -w "$tracefs/events/$e/enable" ]; then events="$events $e"; fi
    done
  fi
fi
# The tracefs settings this script changes, as they were, to be put back at the end.
saved_on="" saved_clock="" saved_enables=""
if [ "$tracing" = 1 ]; then
  saved_on="$(cat "$tracefs/tracing_on")"
  saved_clock="$(sed -n 's/.*\[\(.*\)\].*/\1/p' "$tracefs/trace_clock")"
  for e in $events; do saved_enables="$saved_enables $(cat "$tracefs/events/$e/enable")"; done
fi
reader=""
restore_trace() {
  [ "$tracing" = 1 ] || return 0
  tracing=0  # once
  echo 0 >"$tracefs/tracing_on" 2>/dev/null || true
  [ -z "$reader" ] || kill "$reader" 2>/dev/null || true
  reader=""
  set -- $saved_enables
  for e in $events; do echo "${1:-0}" >"$tracefs/events/$e/enable" 2>/dev/null || true; shift || true; done
  [ -z "$saved_clock" ] || echo "$saved_clock" >"$tracefs/trace_clock" 2>/dev/null || true
  [ -z "$saved_on" ] || echo "$saved_on" >"$tracefs/tracing_on" 2>/dev/null || true
  if [ "$mounted" = 1 ]; then umount "$tracefs" 2>/dev/null || true; fi
}
system=""
cleanup() {
  [ -z "$system" ] || { kill -TERM "$system" 2>/dev/null || true; wait "$system" 2>/dev/null || true; }
  restore_trace
}
trap cleanup EXIT

BUILD_DIR="$build" SKIP_BUILD="${SKIP_BUILD:-0}" DURATION_S="$duration" OUT_DIR="$out" \
  "$root/deploy/run_system.sh" >"$out/system.console" 2>&1 &
system=$!
# Wait until the loop runs (run_system.sh prints the first swap a few seconds after that).
export QUAD_DDS_DOMAIN="${QUAD_DDS_DOMAIN:-0}"
flying=0
for _ in $(seq 1 300); do
  if "$build/services/controller/quadctl" --timeout 1 status 2>/dev/null |
    grep -q '^states_received=[1-9]'; then
    flying=1
    break
  fi
  kill -0 "$system" 2>/dev/null || { cat "$out/system.console"; exit 1; }
  sleep 0.1
done
if [ "$flying" != 1 ]; then
  echo "machine_stalls: the controller answered no state; see $out/system.console" >&2
  exit 1
fi
sleep 1
trace_running=0
if [ "$tracing" = 1 ]; then
  trace_running=1
  echo 0 >"$tracefs/tracing_on"
  echo mono >"$tracefs/trace_clock"
  echo >"$tracefs/trace"
  for e in $events; do echo 1 >"$tracefs/events/$e/enable"; done
  cat "$tracefs/trace_pipe" >"$out/trace.txt" &
  reader=$!
  echo 1 >"$tracefs/tracing_on"
fi
"$build/bench/wakeup_latency" --seconds "$probe_s" >"$out/wakeup.out"
restore_trace
wait "$system" || { cat "$out/system.console"; exit 1; }
system=""

pick() { grep -E "^($2)=" "$1" | sed 's/=/ = /' || true; }
echo "== machine stalls while the system flies (${probe_s} s of a ${duration} s flight; outputs in $out)"
echo "-- wake-ups of a 1 ms sleep loop beside the system (bench/wakeup_latency)"
pick "$out/wakeup.out" 'wakeups|lateness_(p50|p99|max)_us|later_than_1_period|later_than_deadline(_queued|_timer_late)?'
if [ "$trace_running" = 1 ]; then
  echo "-- guest-wide silences: no CPU of this machine recorded an event (tracefs)"
  # Events the ring buffer dropped would look like silences: say how many there were.
  echo "lost_event_reports = $(grep -c 'LOST.*EVENTS' "$out/trace.txt" || true)"
  # The timestamp is the field ending in ':' after the flags field; sort all CPUs' events by it.
  awk '{ for (i = 1; i <= NF; ++i) if ($i ~ /^[0-9]+\.[0-9]+:$/) { sub(":", "", $i); print $i; break } }' \
    "$out/trace.txt" | sort -n | awk '
      NR > 1 { g = ($1 - p) * 1e3; if (g > 1) ++n1; if (g > 2) ++n2; if (g > 5) ++n5;
               if (g > 1) silent += g; if (g > mx) mx = g }
      { p = $1 }
      END { printf "events = %d\nsilences_over_1ms = %d\nsilences_over_2ms = %d\n", NR, n1, n2;
            printf "silences_over_5ms = %d\nsilence_max_ms = %.2f\nsilent_ms_in_silences_over_1ms = %.1f\n",
                   n5, mx, silent }'
  echo "-- per-CPU silences: one CPU recorded no event while the others may have (a CPU with"
  echo "   nothing to do is silent too; one that a due timer should have woken was not run)"
  awk '{ for (i = 1; i <= NF; ++i) if ($i ~ /^\[[0-9]+\]$/) { cpu = $i; break }
         for (; i <= NF; ++i) if ($i ~ /^[0-9]+\.[0-9]+:$/) { sub(":", "", $i); print cpu, $i; break } }' \
    "$out/trace.txt" | sort -k1,1 -k2,2n | awk '
      $1 == c { g = ($2 - p) * 1e3; if (g > 5) { ++n5[c] } if (g > mx[c]) mx[c] = g }
      { c = $1; p = $2; seen[c] = 1 }
      END { for (k in seen) printf "cpu %s: silences_over_5ms = %d, silence_max_ms = %.2f\n",
                                   k, n5[k], mx[k] }' | sort
else
  echo "-- guest-wide silences: not measured (needs root and tracefs)"
fi
echo "-- deadline misses (5 ms) over the whole flight, each writer on its own clock"
echo "-- plant (state writer)"
pick "$out/plant.out" 'deadline_misses(_queued|_timer_late)?|state_gap_max_ms|controls_missing|overruns'
echo "-- controller (control writer)"
pick "$out/controller.out" 'deadline_misses|control_gap_max_ms'
