#!/usr/bin/env bash
# Cost of the latency injection stage (a benchmark, not a test; docs/benchmarks.md, Latency
# injection). Flies quad_plant + quad_controller + quad_monitor in real time at 1 kHz with the
# default config for DURATION_S (default 10) seconds, ROUNDS (default 3) times per variant, the
# variants interleaved so that the shared machine's load falls on each alike:
#   base  the binaries of BASE_BUILD_DIR: a build of the code without the injection stage
#         (skipped when BASE_BUILD_DIR is unset)
#   off   this build, no injection block (no stage: the loop's own code path)
#   zero  this build, a stage on both directions that injects nothing (delay 0): the stage's
#         own cost (one more thread hop per sample and direction)
# and prints, per run, the plant's loop latency p50/p99/max [us] and each process's CPU [% of
# one core]. Environment: BUILD_DIR (default build), BASE_BUILD_DIR, QUAD_DDS_DOMAIN (default
# 169), OUT_DIR (default results/injection_cost), DURATION_S, ROUNDS.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
base="${BASE_BUILD_DIR:-}"
domain="${QUAD_DDS_DOMAIN:-169}"
out="${OUT_DIR:-$root/results/injection_cost}"
duration="${DURATION_S:-10}"
rounds="${ROUNDS:-3}"
profiles="$root/deploy/dds/quad_qos.xml"
mkdir -p "$out"
cp "$root/deploy/config/system.pb.txt" "$out/off.pb.txt"
cp "$out/off.pb.txt" "$out/zero.pb.txt"
echo 'injection { state_to_controller {} control_to_plant {} }' >>"$out/zero.pb.txt"

fly() {  # fly <variant> <build dir> <config> <tag>
  local bin="$2/services" cfg="$3" tag="$4"
  local common=(--config "$cfg" --domain "$domain" --profiles "$profiles")
  "$bin/monitor/quad_monitor" "${common[@]}" --log "$out/$tag.qlog" >"$out/$tag.monitor.out" 2>"$out/$tag.monitor.log" &
  local mon=$!
  "$bin/controller/quad_controller" "${common[@]}" >"$out/$tag.controller.out" 2>"$out/$tag.controller.log" &
  local ctl=$!
  "$bin/plant/quad_plant" "${common[@]}" --duration "$duration" >"$out/$tag.plant.out" 2>"$out/$tag.plant.log"
  sleep 0.5
  kill -INT "$ctl" "$mon"
  wait "$ctl" "$mon"
  local v p50 p99 max
  v() { grep -E "^$1=" "$2" | cut -d= -f2; }
  printf '%-5s round %s: loop latency p50 %8s  p99 %8s  max %9s us;  CPU plant %5s  controller %5s  monitor %5s %%\n' \
    "$1" "${tag##*.}" "$(v loop_latency_p50_us "$out/$tag.plant.out")" \
    "$(v loop_latency_p99_us "$out/$tag.plant.out")" "$(v loop_latency_max_us "$out/$tag.plant.out")" \
    "$(v cpu_percent_of_one_core "$out/$tag.plant.out")" \
    "$(v cpu_percent_of_one_core "$out/$tag.controller.out")" \
    "$(v cpu_percent_of_one_core "$out/$tag.monitor.out")"
}

echo "== injection stage cost: ${rounds} x ${duration} s at 1 kHz per variant (outputs in $out)"
for r in $(seq 1 "$rounds"); do
  if [ -n "$base" ]; then fly base "$base" "$out/off.pb.txt" "base.$r"; fi
  fly off "$build" "$out/off.pb.txt" "off.$r"
  fly zero "$build" "$out/zero.pb.txt" "zero.$r"
done
