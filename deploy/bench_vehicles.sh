#!/usr/bin/env bash
# Vehicles on one DDS domain (a benchmark, not a test; docs/benchmarks.md, Vehicles on one
# domain). For each N in NS (default "1 2 4 8") flies N quad_plant + quad_controller pairs,
# vehicle ids 1..N, all on one domain, in real time at 1 kHz for DURATION_S (default 10) s; each
# pair has its own config: deploy/config/system.pb.txt with `vehicle_id: k` and without its
# cpu_affinity lines (the pairs share every CPU). No monitor runs.
# Prints one line per pair and a summary per N:
#   loop latency p50 / p99  each plant's own figures (state published -> its control received,
#                           on the plant's steady clock): median and max over the pairs [us]
#   failsafe entries, overruns (cycles woken > 1 period late), controls missing: sums over plants
#   foreign samples         states of other vehicles the controllers received and dropped
#                           (states_rejected) and controls of other vehicles the plants ignored
#                           (their log): what per-vehicle scoping removes
#   CPU per pair in flight  plant + controller CPU time over a window inside every flight (from
#                           /proc/PID/stat: from 1 s after the last plant's loop started to 1 s
#                           before the first one's DURATION_S end; none if under 1 s): mean and
#                           max over the pairs, and the sum over all processes [% of one core]
#   CPU per pair, lifetime  the same from the summaries' cpu_percent_of_one_core (each over its
#                           process's lifetime: the flight plus discovery, security handshakes
#                           and shutdown)
#   plant wall              each plant's wall_s: its flight of DURATION_S s at 1 kHz, stretched
#                           when the loop cannot keep the rate, plus its wait for a first control
#   load average            uptime before and after the N pairs flew
# Environment: SKIP_BUILD=1 (use an existing build), BUILD_DIR (default build), OUT_DIR (default
# results/bench_vehicles), QUAD_DDS_DOMAIN (default 224), NS, DURATION_S, SECURITY (secure,
# insecure or default: deploy/security_mode.sh; default: secure, with $QUAD_DDS_KEYSTORE or
# OUT_DIR/keystore made on first use), SERVICE_FLAGS (further flags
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
security="${SECURITY:-secure}"
read -r -a service_flags <<<"${SERVICE_FLAGS:-}"
bin="$build/services"
for b in plant/quad_plant controller/quad_controller; do
  [ -x "$bin/$b" ] || { echo "bench_vehicles: $bin/$b missing (build first, or set BUILD_DIR)" >&2; exit 1; }
done
if ! [[ "$duration" =~ ^[0-9]+(\.[0-9]+)?$ ]] || awk -v d="$duration" 'BEGIN { exit !(d <= 0) }'; then
  echo "bench_vehicles: DURATION_S '$duration': allowed a number of seconds > 0" >&2
  exit 2
fi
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
clk_tck="$(getconf CLK_TCK)"
# cpu_ticks PID: user + system CPU time of a running process [clock ticks], "-" when it has ended.
cpu_ticks() {
  local st f
  st="$(cat "/proc/$1/stat" 2>/dev/null)" || { echo -; return; }
  read -r -a f <<<"${st##*) }"  # f[0] is field 3 (state): utime and stime are fields 14 and 15
  echo $((f[11] + f[12]))
}
now() { date +%s.%N; }
declare -A t0=() t1=()  # CPU ticks of each service at the start and the end of the window
w0=0 w1=0               # the window's start and end [s]
# window_cpu PID: its CPU in the window [% of one core], "-" without one.
window_cpu() {
  local a="${t0[$1]:--}" b="${t1[$1]:--}"
  if [ "$a" = - ] || [ "$b" = - ]; then echo -; return; fi
  awk -v a="$a" -v b="$b" -v t="$clk_tck" -v w0="$w0" -v w1="$w1" \
    'BEGIN { printf "%.1f", 100 * (b - a) / t / (w1 - w0) }'
}
plus() {  # plus A B: A + B, "-" when either is "-"
  if [ "$1" = - ] || [ "$2" = - ]; then echo -; else awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", a + b }'; fi
}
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
    # The pairs share the machine's CPUs: the shipped one-vehicle placement (plant and
    # controller on CPU 1, cpu_affinity) is dropped.
    sed -E -e "s/^vehicle_id: *[0-9]+/vehicle_id: $k/" -e '/^ *cpu_affinity:/d' \
      "$root/deploy/config/system.pb.txt" >"$dir/v$k.pb.txt"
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
  # The in-flight CPU window: from 1 s after the last plant's loop started to 1 s before the
  # first one's flight of DURATION_S would end (a loop that falls behind only flies longer);
  # none when that is shorter than 1 s. Plants whose loop has not started 3 s after the first
  # one's (no first control yet: a slow or failed handshake) and their controllers are left out.
  t0=() t1=()
  first="" last="" end=$((SECONDS + 60))
  declare -A seen=()
  while [ "${#seen[@]}" -lt "$n" ] && [ "$SECONDS" -lt "$end" ]; do
    if [ -n "$first" ] && awk -v f="$first" -v t="$(now)" 'BEGIN { exit !(t > f + 3) }'; then break; fi
    for k in $(seq 1 "$n"); do
      [ -n "${seen[$k]:-}" ] && continue
      if grep -q 'real-time loop starts' "$dir/plant$k.log" 2>/dev/null; then
        seen[$k]=started
        last="$(now)"
        first="${first:-$last}"
      elif ! kill -0 "${plants[$((k - 1))]}" 2>/dev/null; then
        seen[$k]=ended
      fi
    done
    sleep 0.05
  done
  pids=()
  for k in $(seq 1 "$n"); do
    if [ "${seen[$k]:-}" = started ]; then pids+=("${plants[$((k - 1))]}" "${controllers[$((k - 1))]}"); fi
  done
  unset seen
  lead="" window=""
  if [ -n "$first" ]; then
    read -r lead window < <(awk -v f="$first" -v l="$last" -v d="$duration" -v t="$(now)" 'BEGIN {
      ws = (l + 1 > t) ? l + 1 : t; we = f + d - 1
      if (we - ws >= 1) printf "%.3f %.3f\n", ws - t, we - ws; else print "" }') || true
  fi
  if [ -n "$window" ]; then
    sleep "$lead"
    w0="$(now)"
    for p in "${pids[@]}"; do t0[$p]="$(cpu_ticks "$p")"; done
    sleep "$window" &
    live+=($!)
    wait $!  # a signal's trap runs at once, not after the sleep
    w1="$(now)"
    for p in "${pids[@]}"; do t1[$p]="$(cpu_ticks "$p")"; done
  fi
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
    pw="$(window_cpu "${plants[$((k - 1))]}")" cw="$(window_cpu "${controllers[$((k - 1))]}")"
    pl="$(v cpu_percent_of_one_core "$po")" cl="$(v cpu_percent_of_one_core "$co")"
    # columns: 1 k, 2 exit, 3 wall, 4 p50, 5 p99, 6 failsafe, 7 overruns, 8 missing, 9 foreign
    # states, 10 foreign controls, 11-13 in-flight CPU plant / controller / pair, 14-16 lifetime
    echo "$k ${plant_rc[$((k - 1))]} $(v wall_s "$po") $(v loop_latency_p50_us "$po")" \
         "$(v loop_latency_p99_us "$po") $(v failsafe_entries "$po") $(v overruns "$po")" \
         "$(v controls_missing "$po") $(v states_rejected "$co") ${ignored:-0}" \
         "$pw $cw $(plus "$pw" "$cw") $pl $cl $(plus "$pl" "$cl")" >>"$dir/pairs.txt"
  done
  while read -r k rc wall p50 p99 fs ov miss srej cign pw cw pairw pl cl pairl; do
    printf '  vehicle %2s: exit %s, wall %6s s; loop latency p50 %7s p99 %8s us; failsafe %3s, overruns %4s, missing %5s; foreign states %6s, controls %6s; CPU in flight %5s + %5s = %5s %%, lifetime %5s + %5s = %5s %%\n' \
      "$k" "$rc" "$wall" "$p50" "$p99" "$fs" "$ov" "$miss" "$srej" "$cign" "$pw" "$cw" "$pairw" "$pl" "$cl" "$pairl"
  done <"$dir/pairs.txt"
  col() { awk -v c="$1" '$c != "" && $c != "-" { print $c }' "$dir/pairs.txt"; }
  sum() { col "$1" | awk '{ s += $1 } END { printf "%g", s }'; }
  read -r _ _ wall_max < <(col 3 | stats)
  read -r p50_med _ p50_max < <(col 4 | stats)
  read -r p99_med _ p99_max < <(col 5 | stats)
  read -r _ cpuw_mean cpuw_max < <(col 13 | stats)
  read -r _ cpul_mean cpul_max < <(col 16 | stats)
  echo "  N = $n: longest plant wall $wall_max s; loop latency p50 median $p50_med max $p50_max us," \
       "p99 median $p99_med max $p99_max us; failsafe entries $(sum 6), overruns $(sum 7)," \
       "controls missing $(sum 8); foreign states $(sum 9), foreign controls $(sum 10);" \
       "plants ending other than 0: $(awk '$2 != 0 { printf "%svehicle %s (exit %s)", n++ ? ", " : "", $1, $2 } END { if (!n) printf "none" }' "$dir/pairs.txt")"
  echo "  N = $n: CPU per pair in flight mean $cpuw_mean max $cpuw_max %, all pairs $(sum 13) %;" \
       "lifetime mean $cpul_mean max $cpul_max %, all pairs $(sum 16) % of one core"
  sleep 1  # the sockets of this N's participants are gone before the next N starts
done
exit "$status"
