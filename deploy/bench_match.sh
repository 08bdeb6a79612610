#!/usr/bin/env bash
# Match-time benchmark (not a test): RUNS (default 20) times, starts a monitor and a controller
# (and with WITH_PLANT=1 a 2 s paced lockstep plant) together on a domain of their own and
# prints how long the monitor took to hear the controller's status (its log line "controller
# status heard"): with DDS-Security each pair of participants authenticates on its own, and a
# handshake message that arrives before the other side has discovered the sender is resent
# about a second later (docs/security.md, Known limits). A run not matched within TIMEOUT_S
# (default 15) is counted as stuck and its outputs are kept.
# Environment: BUILD_DIR (default build; e.g. build-asan for the sanitizer build),
# QUAD_DDS_DOMAIN (default 230), OUT_DIR (default results/bench_match), RUNS, WITH_PLANT,
# TIMEOUT_S, QUAD_DDS_KEYSTORE (default results/keystore, made on first use by
# deploy/make_keystore.sh) or QUAD_DDS_INSECURE=1 (without DDS-Security), as deploy/run_system.sh.
# Prints one line per run (seconds, or "stuck"), then n, min, p50, p90, max and the stuck count.
set -euo pipefail
case "${1:-}" in
  -h | --help)
    sed -n '2,13p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
  "") ;;
  *)
    echo "bench_match.sh: no arguments (got '$1'); settings come from the environment, see --help" >&2
    exit 2
    ;;
esac
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
domain="${QUAD_DDS_DOMAIN:-230}"
runs="${RUNS:-20}"
with_plant="${WITH_PLANT:-0}"
timeout_s="${TIMEOUT_S:-15}"
out="${OUT_DIR:-$root/results/bench_match}"
[[ "$runs" =~ ^[1-9][0-9]{0,3}$ ]] || { echo "bench_match.sh: RUNS must be 1..9999, got '$runs'" >&2; exit 2; }
[[ "$timeout_s" =~ ^[1-9][0-9]{0,2}$ ]] || { echo "bench_match.sh: TIMEOUT_S must be 1..999 s, got '$timeout_s'" >&2; exit 2; }
[[ "$with_plant" == 0 || "$with_plant" == 1 ]] || { echo "bench_match.sh: WITH_PLANT must be 0 or 1, got '$with_plant'" >&2; exit 2; }
for b in monitor/quad_monitor controller/quad_controller plant/quad_plant; do
  [[ -x "$build/services/$b" ]] || { echo "bench_match.sh: $build/services/$b not built (BUILD_DIR)" >&2; exit 1; }
done
if [ "${QUAD_DDS_INSECURE:-0}" != "1" ]; then
  export QUAD_DDS_KEYSTORE="${QUAD_DDS_KEYSTORE:-$root/results/keystore}"
  bash "$root/deploy/make_keystore.sh" "$QUAD_DDS_KEYSTORE" >/dev/null
fi
mkdir -p "$out"
config="$out/system.pb.txt"
echo 'plant { mode: PLANT_LOCKSTEP duration_s: 2 lockstep_paced: true }' >"$config"
common=(--config "$config" --domain "$domain" --profiles "$root/deploy/dds/quad_qos.xml")

pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
trap 'exit 130' INT TERM

echo "== monitor hears controller: $runs starts$([ "$with_plant" = 1 ] && echo ', a plant started with them'), ${timeout_s} s at most each"
echo "   build $build; DDS-Security: ${QUAD_DDS_KEYSTORE:-off (QUAD_DDS_INSECURE=1)}; outputs of stuck runs in $out"
times=()
stuck=0
for i in $(seq 1 "$runs"); do
  d="$out/run$i"
  rm -rf "$d"
  mkdir -p "$d"
  start_ns=$(date +%s%N)
  "$build/services/monitor/quad_monitor" "${common[@]}" --log "$d/run.qlog" >"$d/monitor.out" 2>"$d/monitor.err" &
  mon=$!; pids+=("$mon")
  "$build/services/controller/quad_controller" "${common[@]}" >"$d/controller.out" 2>"$d/controller.err" &
  ctl=$!; pids+=("$ctl")
  pl=""
  if [ "$with_plant" = 1 ]; then
    "$build/services/plant/quad_plant" "${common[@]}" --trajectory "$d/plant.csv" >"$d/plant.out" 2>"$d/plant.err" &
    pl=$!; pids+=("$pl")
  fi
  heard=""
  end_ns=$((start_ns + timeout_s * 1000000000))
  while [ "$(date +%s%N)" -lt "$end_ns" ]; do
    if grep -q "controller status heard" "$d/monitor.err"; then heard=$(date +%s%N); break; fi
    sleep 0.02
  done
  if [ -n "$heard" ]; then
    t=$(awk -v a="$start_ns" -v b="$heard" 'BEGIN { printf "%.2f", (b - a) / 1e9 }')
    times+=("$t")
    echo "run $i: $t s"
  else
    stuck=$((stuck + 1))
    echo "run $i: stuck (not heard within ${timeout_s} s; outputs kept in $d)"
  fi
  if [ -n "$pl" ]; then
    for _ in $(seq 1 300); do kill -0 "$pl" 2>/dev/null || break; sleep 0.1; done
    kill -INT "$pl" 2>/dev/null || true
    wait "$pl" 2>/dev/null || true
  fi
  kill -INT "$mon" "$ctl" 2>/dev/null || true
  wait "$mon" "$ctl" 2>/dev/null || true
  pids=()
  [ -z "$heard" ] || rm -rf "$d"
done
# Quantiles of the sorted times: the value at rank ceil(q * n).
printf '%s\n' "${times[@]:-}" | grep . | sort -n | awk -v stuck="$stuck" '{ v[++n] = $1 }
  function at(q,   r) { r = int(q * n); if (r < q * n) r++; if (r < 1) r = 1; return v[r] }
  END {
    if (n == 0) { printf "heard n=0; stuck=%d\n", stuck; exit }
    printf "heard n=%d min=%.2f p50=%.2f p90=%.2f max=%.2f s; stuck=%d\n", n, v[1], at(0.5),
           at(0.9), v[n], stuck
  }'
