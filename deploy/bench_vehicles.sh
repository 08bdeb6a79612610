#!/usr/bin/env bash
# Vehicles on one DDS domain (a benchmark, not a test; docs/benchmarks.md, Vehicles on one
# domain). For each N in NS (default "1 2 4 8") flies N quad_plant + quad_controller pairs,
# vehicle ids 1..N, all on one domain, in real time at 1 kHz for DURATION_S (default 10) s; each
# pair has its own config: deploy/config/system.pb.txt with `vehicle_id: k`. No monitor runs.
# Prints one line per pair and a summary per N:
#   loop latency p50 / p99  each plant's own figures (state published -> its control received,
#                           on the plant's steady clock): median and max over the pairs [us]
#   failsafe entries, overruns (cycles woken > 1 period late), controls missing: sums over plants
#   foreign samples         states of other vehicles the controllers received and dropped
#                           (states_rejected) and controls of other vehicles the plants ignored
#                           (their log): what per-vehicle scoping removes
#   CPU per pair            plant + controller cpu_percent_of_one_core (each over its process's
#                           lifetime: the flight plus discovery and shutdown): mean and max over
#                           pairs, and the sum over all processes [% of one core]
#   plant wall              each plant's wall_s: its flight of DURATION_S s at 1 kHz, stretched
#                           when the loop cannot keep the rate, plus its wait for a first control
#   load average            uptime before and after the N pairs flew
# Environment: SKIP_BUILD=1 (use an existing build), BUILD_DIR (default build), OUT_DIR (default
# results/bench_vehicles), QUAD_DDS_DOMAIN (default 224), NS, DURATION_S, SECURITY (secure,
# insecure or default: deploy/security_mode.sh; default: default), SERVICE_FLAGS (further flags
# for every plant and controller, word-split, e.g. "--log-level warn"), QUAD_DDS_PROFILES.
# Exit status: 0 when every plant ended with 0, else 1 (the figures are printed either way).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
if [ "${SKIP_BUILD:-0}" != "1" ]; then
  "$root/deploy/install_deps.sh"
  BUILD_DIR="$build" "$root/deploy/build.sh"
fi
out="${OUT_DIR:-$root/results/bench_vehicles}"
export QUAD_DDS_DOMAIN="${QUAD_DDS_DOMAIN:-224}"
ns="${NS:-1 2 4 8}"
duration="${DURATION_S:-10}"
security="${SECURITY:-default}"
read -r -a service_flags <<<"${SERVICE_FLAGS:-}"
bin="$build/services"
for b in plant/quad_plant controller/quad_controller; do
  [ -x "$bin/$b" ] || { echo "bench_vehicles: $bin/$b missing (build first, or set BUILD_DIR)" >&2; exit 1; }
done
for n in $ns; do
  if ! [[ "$n" =~ ^[1-9][0-9]*$ ]] || [ "$n" -gt 64 ]; then
    echo "bench_vehicles: NS entry '$n': allowed whole numbers in [1, 64]" >&2
    exit 2
  fi
done
mkdir -p "$out"
# shellcheck source=deploy/security_mode.sh
source "$root/deploy/security_mode.sh"
security_mode "$security" "$out/keystore" || exit 2

live=()  # pids of the services still running
cleanup() {
  local p
  for p in "${live[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  wait_bounded 5 "${live[@]}" || for p in "${live[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  for p in "${live[@]}"; do wait "$p" 2>/dev/null || true; done
  live=()
}
trap cleanup EXIT
trap 'echo "interrupted"; exit 130' INT TERM

# wait_bounded SECONDS PID...: returns 0 once none of the PIDs runs, 1 after SECONDS.
wait_bounded() {
  local end=$((SECONDS + $1)) p running
  shift
  while :; do
    running=0
    for p in "$@"; do if kill -0 "$p" 2>/dev/null; then running=1; fi; done
    [ "$running" = 0 ] && return 0
    [ "$SECONDS" -ge "$end" ] && return 1
    sleep 0.1
  done
}
# v KEY FILE: the value of KEY in a key=value summary, "-" when absent.
v() { local x; x="$(grep -E "^$1=" "$2" 2>/dev/null | tail -1 | cut -d= -f2)" || true; echo "${x:--}"; }
# stats: reads numbers, one a line; prints "median mean max" (empty input: "- - -").
stats() {
  sort -g | awk '{ x[NR] = $1; s += $1 } END {
    if (NR == 0) { print "- - -"; exit }
    m = (NR % 2) ? x[(NR + 1) / 2] : (x[NR / 2] + x[NR / 2 + 1]) / 2
    printf "%.1f %.1f %.1f\n", m, s / NR, x[NR] }'
}

echo "== ${ns// /, } vehicle pairs on DDS domain $QUAD_DDS_DOMAIN, ${duration} s each at 1 kHz," \
     "security: $security${SERVICE_FLAGS:+, flags: $SERVICE_FLAGS} (outputs in $out)"
status=0
for n in $ns; do
  dir="$out/n$n"
  rm -rf "$dir"
  mkdir -p "$dir"
  load_before="$(uptime | sed 's/.*load average: //')"
  controllers=() plants=()
  for k in $(seq 1 "$n"); do
    sed -E "s/^vehicle_id: *[0-9]+/vehicle_id: $k/" "$root/deploy/config/system.pb.txt" >"$dir/v$k.pb.txt"
    grep -q "^vehicle_id: $k\b" "$dir/v$k.pb.txt" ||
      { echo "bench_vehicles: no vehicle_id line in deploy/config/system.pb.txt" >&2; exit 1; }
    "$bin/controller/quad_controller" --config "$dir/v$k.pb.txt" "${service_flags[@]}" \
      >"$dir/controller$k.out" 2>"$dir/controller$k.log" &
    controllers+=($!); live+=($!)
  done
  for k in $(seq 1 "$n"); do
    "$bin/plant/quad_plant" --config "$dir/v$k.pb.txt" --duration "$duration" "${service_flags[@]}" \
      >"$dir/plant$k.out" 2>"$dir/plant$k.log" &
    plants+=($!); live+=($!)
  done
  # A plant ends by itself: after its flight, or after plant.start_timeout_s (30 s) without a
  # first control. Past that bound (and 30 s of slack for a loaded machine) it is interrupted.
  if ! wait_bounded $((30 + ${duration%.*} + 30)) "${plants[@]}"; then
    echo "bench_vehicles: N=$n: plants still running after the bound, interrupting them" >&2
    for p in "${plants[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  fi
  plant_rc=()
  for p in "${plants[@]}"; do
    rc=0; wait "$p" || rc=$?
    plant_rc+=("$rc")
    if [ "$rc" != 0 ]; then status=1; fi
  done
  sleep 0.5  # the controllers take the last states
  for p in "${controllers[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  if ! wait_bounded 10 "${controllers[@]}"; then
    echo "bench_vehicles: N=$n: controllers still running 10 s after SIGINT, killing them" >&2
    for p in "${controllers[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  fi
  for p in "${controllers[@]}"; do wait "$p" 2>/dev/null || true; done
  live=()
  load_after="$(uptime | sed 's/.*load average: //')"

  echo "-- N = $n (load average before: $load_before; after: $load_after)"
  : >"$dir/pairs.txt"
  for k in $(seq 1 "$n"); do
    po="$dir/plant$k.out" co="$dir/controller$k.out"
    ignored="$(sed -nE 's/.*ignored ([0-9]+) controls addressed to other vehicles.*/\1/p' "$dir/plant$k.log" | tail -1)"
    pc="$(v cpu_percent_of_one_core "$po")" cc="$(v cpu_percent_of_one_core "$co")"
    pair_cpu=-
    if [ "$pc" != - ] && [ "$cc" != - ]; then pair_cpu="$(awk -v a="$pc" -v b="$cc" 'BEGIN { printf "%.1f", a + b }')"; fi
    printf '%s %s %s %s %s %s %s %s %s %s %s %s\n' "$k" "${plant_rc[$((k - 1))]}" \
      "$(v loop_latency_p50_us "$po")" "$(v loop_latency_p99_us "$po")" \
      "$(v failsafe_entries "$po")" "$(v overruns "$po")" "$(v controls_missing "$po")" \
      "$(v states_rejected "$co")" "${ignored:-0}" "$pc $cc" "$pair_cpu" "$(v wall_s "$po")" >>"$dir/pairs.txt"
  done
  while read -r k rc p50 p99 fs ov miss srej cign pc cc pair wall; do
    printf '  vehicle %2s: exit %s  plant wall %6s s  loop latency p50 %7s  p99 %8s us  failsafe %3s  overruns %4s  missing %5s  foreign states %7s  foreign controls %7s  CPU plant %5s + controller %5s = %5s %%\n' \
      "$k" "$rc" "$wall" "$p50" "$p99" "$fs" "$ov" "$miss" "$srej" "$cign" "$pc" "$cc" "$pair"
  done <"$dir/pairs.txt"
  col() { awk -v c="$1" '$c != "" && $c != "-" { print $c }' "$dir/pairs.txt"; }
  sum() { col "$1" | awk '{ s += $1 } END { printf "%g", s }'; }
  read -r p50_med _ p50_max < <(col 3 | stats)
  read -r p99_med _ p99_max < <(col 4 | stats)
  read -r _ cpu_mean cpu_max < <(col 12 | stats)
  read -r _ _ wall_max < <(col 13 | stats)
  cpu_total="$(col 12 | awk '{ s += $1 } END { printf "%.1f", s }')"
  printf '  N = %s: plant wall max %s s; loop latency p50 median %s max %s us, p99 median %s max %s us; failsafe entries %s; overruns %s; controls missing %s; foreign states %s, foreign controls %s; CPU per pair mean %s max %s %%, all %s %% of one core\n' \
    "$n" "$wall_max" "$p50_med" "$p50_max" "$p99_med" "$p99_max" "$(sum 5)" "$(sum 6)" "$(sum 7)" "$(sum 8)" \
    "$(sum 9)" "$cpu_mean" "$cpu_max" "$cpu_total"
  sleep 1  # the sockets of this N's participants are gone before the next N starts
done
exit "$status"
