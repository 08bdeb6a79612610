#!/usr/bin/env bash
# Churn benchmark (not a test): what honest participants coming and going cost the 1 kHz loop.
# Each run flies deploy/run_system.sh (plant, controller, monitor; a swap to modified 1 s after
# the loop starts and back 1 s later) for DURATION_S (default 40) seconds. While it flies, an
# operator runs `quadctl status` every STATUS_PERIOD_S (default 1; 0 = never) seconds, and a
# second monitor is started and stopped MONITOR_STARTS (default 8) times, each up for 2 s. Each
# is a new participant; with DDS-Security, a new handshake with the plant and the controller.
# Flies ROUNDS (default 2) rounds, each flying every mode of MODES (default "secure insecure";
# deploy/security_mode.sh) once in that order. Prints per run the plant's failsafe entries,
# missing controls, cycles, loop latency p50/p99, the longest time between two published states
# (gap_ms: a stalled loop, which counts as one missing control) and the churn done; then per
# mode the median over its rounds and the longest gap of all. Target: secure, no failsafe entry
# and no more missing controls than insecure (docs/benchmarks.md, Participants that come and go).
# A flood: with FLOOD_RATE > 0, quad_flood (tests/tools) also creates FLOOD_RATE participants a
# second for the flight, each deleted after 0.5 s. FLOOD_KIND foreign (default): identities of
# another CA (a keystore made once in OUT_DIR/foreign_keystore), each a refused handshake;
# unauthenticated: participants without DDS-Security. FLOOD_DOMAIN (default: the flight's)
# moves the flood to another domain, which leaves only the flooder's own CPU.
# Environment: BUILD_DIR (default build), CONFIG (default deploy/config/system.pb.txt),
# QUAD_DDS_DOMAIN (default 221), OUT_DIR (default results/bench_churn; run outputs in
# OUT_DIR/<mode>.<round>/), DURATION_S, STATUS_PERIOD_S, MONITOR_STARTS, FLOOD_RATE,
# FLOOD_KIND, FLOOD_DOMAIN, MODES, ROUNDS,
# QUAD_DDS_KEYSTORE (the secure mode's keystore; default OUT_DIR/keystore, made on first use).
set -euo pipefail
case "${1:-}" in
  -h | --help)
    sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
  "") ;;
  *)
    echo "bench_churn.sh: no arguments (got '$1'); settings come from the environment, see --help" >&2
    exit 2
    ;;
esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
duration="${DURATION_S:-40}"
monitor_starts="${MONITOR_STARTS:-8}"
status_period="${STATUS_PERIOD_S:-1}"
modes="${MODES:-secure insecure}"
rounds="${ROUNDS:-2}"
out="${OUT_DIR:-$root/results/bench_churn}"
export QUAD_DDS_DOMAIN="${QUAD_DDS_DOMAIN:-221}"
flood_rate="${FLOOD_RATE:-0}"
flood_kind="${FLOOD_KIND:-foreign}"
flood_domain="${FLOOD_DOMAIN:-$QUAD_DDS_DOMAIN}"
[[ "$duration" =~ ^[1-9][0-9]{1,3}$ ]] || { echo "bench_churn.sh: DURATION_S must be 10..9999 s, got '$duration'" >&2; exit 2; }
[[ "$monitor_starts" =~ ^[0-9]{1,3}$ ]] || { echo "bench_churn.sh: MONITOR_STARTS must be 0..999, got '$monitor_starts'" >&2; exit 2; }
[[ "$status_period" =~ ^[0-9]{1,3}$ ]] || { echo "bench_churn.sh: STATUS_PERIOD_S must be 0..999 s (0: no quadctl), got '$status_period'" >&2; exit 2; }
[[ "$flood_rate" =~ ^[0-9]{1,3}$ ]] || { echo "bench_churn.sh: FLOOD_RATE must be 0..999 participants/s, got '$flood_rate'" >&2; exit 2; }
[[ "$flood_kind" == foreign || "$flood_kind" == unauthenticated ]] || { echo "bench_churn.sh: FLOOD_KIND must be foreign or unauthenticated, got '$flood_kind'" >&2; exit 2; }
[[ "$flood_domain" =~ ^[0-9]{1,3}$ ]] && [ "$flood_domain" -le 232 ] || { echo "bench_churn.sh: FLOOD_DOMAIN must be 0..232, got '$flood_domain'" >&2; exit 2; }
[[ "$rounds" =~ ^[1-9][0-9]?$ ]] || { echo "bench_churn.sh: ROUNDS must be 1..99, got '$rounds'" >&2; exit 2; }
for m in $modes; do
  case "$m" in secure | secure-sign | secure-none | insecure | default) ;; *)
    echo "bench_churn.sh: MODES entry '$m': allowed secure, secure-sign, secure-none, insecure, default" >&2
    exit 2
    ;;
  esac
done
bin="$build/services"
for b in monitor/quad_monitor controller/quad_controller controller/quadctl plant/quad_plant; do
  [[ -x "$bin/$b" ]] || { echo "bench_churn.sh: $bin/$b not built (BUILD_DIR)" >&2; exit 1; }
done
config="${CONFIG:-$root/deploy/config/system.pb.txt}"
mkdir -p "$out"
flood_bin="$build/tests/tools/quad_flood"
flood_flags=()
if [ "$flood_rate" -gt 0 ]; then
  [[ -x "$flood_bin" ]] || { echo "bench_churn.sh: $flood_bin not built (BUILD_DIR)" >&2; exit 1; }
  if [ "$flood_kind" = foreign ]; then
    bash "$root/deploy/make_keystore.sh" "$out/foreign_keystore" >"$out/foreign_keystore.make.log" 2>&1 ||
      { echo "bench_churn.sh: deploy/make_keystore.sh $out/foreign_keystore failed:" >&2; cat "$out/foreign_keystore.make.log" >&2; exit 1; }
    flood_flags=(--keystore "$out/foreign_keystore")
  else
    flood_flags=(--insecure)
  fi
fi
# shellcheck source=deploy/security_mode.sh
source "$root/deploy/security_mode.sh"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# v KEY FILE: the value of KEY in a key=value summary, "-" when absent.
v() { local x; x="$(grep -E "^$1=" "$2" 2>/dev/null | tail -1 | cut -d= -f2)" || true; echo "${x:--}"; }

# churn DIR FLIGHT_PID: until 2 s before the flight's end, `quadctl status` every
# STATUS_PERIOD_S seconds and MONITOR_STARTS monitors of 2 s each, spread over the flight.
# Prints "STATUS_RUNS MONITOR_RUNS".
churn() {
  local dir="$1" flight="$2" statuses=0 monitors=0 mon="" mon_until=0 next_status=0 next_monitor=1
  local start=$SECONDS t=0
  local every=$(( monitor_starts > 0 ? (duration - 4) / monitor_starts : duration ))
  [ "$every" -ge 3 ] || every=3
  while kill -0 "$flight" 2>/dev/null && [ "$t" -lt "$((duration - 2))" ]; do
    if [ -z "$mon" ] && [ "$monitors" -lt "$monitor_starts" ] && [ "$t" -ge "$next_monitor" ]; then
      "$bin/monitor/quad_monitor" --config "$config" --log "$dir/churn_monitor.$monitors.qlog" \
        >"$dir/churn_monitor.$monitors.out" 2>"$dir/churn_monitor.$monitors.log" &
      mon=$!; pids+=("$mon"); mon_until=$((t + 2)); next_monitor=$((next_monitor + every))
    fi
    if [ "$status_period" -gt 0 ] && [ "$t" -ge "$next_status" ]; then
      "$bin/controller/quadctl" --timeout 1 status >>"$dir/churn_quadctl.out" 2>&1 || true
      statuses=$((statuses + 1)); next_status=$((t + status_period))
    fi
    if [ -n "$mon" ] && [ "$t" -ge "$mon_until" ]; then
      kill -INT "$mon" 2>/dev/null || true
      wait "$mon" 2>/dev/null || true
      mon=""; monitors=$((monitors + 1))
    fi
    sleep 0.2
    t=$((SECONDS - start))
  done
  if [ -n "$mon" ]; then kill -INT "$mon" 2>/dev/null || true; wait "$mon" 2>/dev/null || true; monitors=$((monitors + 1)); fi
  echo "$statuses $monitors"
}

echo "== churn: ${duration} s at 1 kHz per run, quadctl status every ${status_period} s, $monitor_starts monitor starts," \
  "flood ${flood_rate}/s ($flood_kind, domain $flood_domain);" \
  "modes: $modes; $rounds rounds; domain $QUAD_DDS_DOMAIN; outputs in $out"
printf '%-10s %5s %9s %8s %9s %9s %9s %8s %8s %8s\n' run failsafe missing cycles p50_us p99_us gap_ms statuses monitors flooded
results="$out/results.txt"
: >"$results"
for r in $(seq 1 "$rounds"); do
  for m in $modes; do
    security_mode "$m" "$out/keystore"
    d="$out/$m.$r"
    rm -rf "$d"
    mkdir -p "$d"
    CONFIG="$config" SKIP_BUILD=1 BUILD_DIR="$build" OUT_DIR="$d" DURATION_S="$duration" \
      SWAP_AT_S=1 SWAP_BACK_AT_S=1 "$root/deploy/run_system.sh" >"$d.console" 2>&1 &
    flight=$!; pids+=("$flight")
    # The churn starts once the flight has started (run_system.sh waits for the matches).
    for _ in $(seq 1 600); do
      grep -q "== swap to modified" "$d.console" 2>/dev/null && break
      kill -0 "$flight" 2>/dev/null || break
      sleep 0.1
    done
    flood=""
    if [ "$flood_rate" -gt 0 ]; then
      env -u QUAD_DDS_KEYSTORE -u QUAD_DDS_INSECURE "$flood_bin" --domain "$flood_domain" \
        --profiles "$root/tests/tools/quad_flood_qos.xml" "${flood_flags[@]}" --rate "$flood_rate" \
        --duration "$((duration - 2))" >"$d/flood.out" 2>"$d/flood.log" &
      flood=$!; pids+=("$flood")
    fi
    read -r statuses monitors < <(churn "$d" "$flight")
    status=0
    if [ -n "$flood" ]; then wait "$flood" || status=$?; fi
    [ "$status" = 0 ] || { echo "bench_churn.sh: quad_flood failed (exit $status):" >&2; tail -5 "$d/flood.log" >&2; exit 1; }
    wait "$flight" || status=$?
    pids=()
    if [ "$status" != 0 ]; then
      echo "bench_churn.sh: run $m.$r failed (exit $status):" >&2
      tail -20 "$d.console" >&2
      exit 1
    fi
    p="$d/plant.out"
    line="$(printf '%-10s %5s %9s %8s %9s %9s %9s %8s %8s %8s' "$m.$r" "$(v failsafe_entries "$p")" \
      "$(v controls_missing "$p")" "$(v cycles "$p")" "$(v loop_latency_p50_us "$p")" \
      "$(v loop_latency_p99_us "$p")" "$(v state_gap_max_ms "$p")" "$statuses" "$monitors" \
      "$(v participants_created "$d/flood.out")")"
    echo "$line"
    echo "$line" >>"$results"
  done
done
# The median over the rounds of each mode (the lower middle value for an even count).
echo "-- median per mode over $rounds rounds"
for m in $modes; do
  awk -v m="$m" '$1 ~ "^" m "\\." { f[++n] = $2; x[n] = $3; a[n] = $5; b[n] = $6; if ($7 + 0 > g) g = $7 + 0 }
    function med(v,   i, j, t, k) {
      for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (v[j] + 0 < v[i] + 0) { t = v[i]; v[i] = v[j]; v[j] = t }
      k = int((n + 1) / 2); return v[k]
    }
    END { if (n) printf "%-10s failsafe=%s missing=%s p50_us=%s p99_us=%s gap_ms_max=%s\n", m, med(f), med(x), med(a), med(b), g }' "$results"
done
