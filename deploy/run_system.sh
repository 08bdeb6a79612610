#!/usr/bin/env bash
# The main job: installs the dependencies, builds, and flies the paper's scenario over DDS on this
# machine. Starts quad_monitor, quad_controller (classic SDRE) and quad_plant (real time, 1 kHz,
# from eq. (82)); swaps to the modified SDRE SWAP_AT_S seconds after the loop starts and back to
# classic SWAP_BACK_AT_S seconds after that; stops everything cleanly and prints the monitor's
# summary. Outputs in ${OUT_DIR:-results/system}: trajectory.csv (plant), run.qlog (monitor run
# log), *.out (key=value summaries), *.log (service logs).
#
# Environment: CONFIG (default deploy/config/system.pb.txt), QUAD_DDS_DOMAIN (default 0),
# OUT_DIR, BUILD_DIR, SKIP_BUILD=1 (use an existing build), DURATION_S (flight time [s], default:
# the config's plant.duration_s), SWAP_AT_S (default 3), SWAP_BACK_AT_S (default 3; "none" = no
# swap back), CHRT (a command prefix for every service, e.g. "taskset -c 1" or "chrt -f 20"),
# PLOTS=1 (after the run, draw the run report from run.qlog: run_timeline.png, run_latency.png
# and the CSV export csv/, with deploy/plot.py run; PLOTS_CHECK=1 adds its --check sidecars),
# QUAD_DDS_KEYSTORE (DDS-Security keystore; default results/keystore, made on first use by
# deploy/make_keystore.sh), QUAD_DDS_INSECURE=1 (without DDS-Security).
# Each service's summary ends with its CPU use (cpu_percent_of_one_core).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
if [ "${SKIP_BUILD:-0}" != "1" ]; then
  "$root/deploy/install_deps.sh"
  BUILD_DIR="$build" "$root/deploy/build.sh"
fi
config="${CONFIG:-$root/deploy/config/system.pb.txt}"
out="${OUT_DIR:-$root/results/system}"
export QUAD_DDS_DOMAIN="${QUAD_DDS_DOMAIN:-0}"
mkdir -p "$out"
# DDS-Security (docs/security.md): the keystore $QUAD_DDS_KEYSTORE, by default results/keystore,
# made on first use; QUAD_DDS_INSECURE=1 flies without DDS-Security.
if [ "${QUAD_DDS_INSECURE:-0}" != "1" ]; then
  export QUAD_DDS_KEYSTORE="${QUAD_DDS_KEYSTORE:-$root/results/keystore}"
  bash "$root/deploy/make_keystore.sh" "$QUAD_DDS_KEYSTORE"
fi
bin="$build/services"
binaries=(plant/quad_plant controller/quad_controller controller/quadctl monitor/quad_monitor)
if [ "${PLOTS:-0}" = "1" ]; then binaries+=(monitor/quad_runlog); fi
for b in "${binaries[@]}"; do
  [ -x "$bin/$b" ] || { echo "run_system: $bin/$b missing (build first, or set BUILD_DIR)" >&2; exit 1; }
done
duration_flag=()
if [ -n "${DURATION_S:-}" ]; then duration_flag=(--duration "$DURATION_S"); fi

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT
trap 'echo "interrupted"; exit 130' INT TERM

echo "== domain $QUAD_DDS_DOMAIN, config $config, outputs in $out," \
  "DDS-Security: ${QUAD_DDS_KEYSTORE:-off (QUAD_DDS_INSECURE=1)}"
start_monitor() {
  ${CHRT:-} "$bin/monitor/quad_monitor" --config "$config" --log "$out/run.qlog" \
    >"$out/monitor.out" 2>"$out/monitor.log" &
  monitor=$!; pids+=("$monitor")
}
start_monitor
${CHRT:-} "$bin/controller/quad_controller" --config "$config" \
  >"$out/controller.out" 2>"$out/controller.log" &
controller=$!; pids+=("$controller")
${CHRT:-} "$bin/plant/quad_plant" --config "$config" --trajectory "$out/trajectory.csv" \
  "${duration_flag[@]}" \
  >"$out/plant.out" 2>"$out/plant.log" &
plant=$!; pids+=("$plant")

# Wait until the controller answers states (the plant starts its clock at the first control).
flying=0
for _ in $(seq 1 300); do
  if "$bin/controller/quadctl" --timeout 1 status 2>/dev/null | grep -q '^states_received=[1-9]'; then
    flying=1
    break
  fi
  sleep 0.1
done
if [ "$flying" != 1 ]; then
  echo "run_system: the controller answered no state within 30 s; logs in $out" >&2
  exit 1
fi
# And the monitor has heard the controller's status and the plant's reports, else it would
# miss the swaps: each pair of participants authenticates on its own, in about 0.1-1.3 s.
heard=0
for _ in $(seq 1 300); do
  if grep -q "controller status heard" "$out/monitor.log" &&
     grep -q "in command since" "$out/monitor.log"; then
    heard=1
    break
  fi
  sleep 0.1
done
if [ "$heard" != 1 ]; then
  missing=""
  grep -q "controller status heard" "$out/monitor.log" || missing="the controller"
  grep -q "in command since" "$out/monitor.log" || missing="${missing:+$missing and }the plant"
  echo "run_system: the monitor has not heard $missing within 30 s: they did not match" \
    "(their DDS-Security handshake did not complete); logs in $out" >&2
  exit 1
fi
sleep "${SWAP_AT_S:-3}"
echo "== swap to modified"
"$bin/controller/quadctl" --timeout 5 swap modified | head -1
if [ "${SWAP_BACK_AT_S:-3}" != "none" ]; then
  sleep "${SWAP_BACK_AT_S:-3}"
  echo "== swap to classic"
  "$bin/controller/quadctl" --timeout 5 swap classic | head -1
fi

status=0
wait "$plant" || status=$?
pids=("$monitor" "$controller")
sleep 0.5  # let the monitor take the last reports
kill -INT "$controller" "$monitor"
wait "$controller" || status=$?
wait "$monitor" || status=$?
pids=()
echo "== plant";      cat "$out/plant.out"
echo "== controller"; cat "$out/controller.out"
echo "== monitor";    cat "$out/monitor.out"
if [ "${PLOTS:-0}" = "1" ]; then
  echo "== plots"
  /usr/bin/python3 "$root/deploy/plot.py" run "$out/run.qlog" --out "$out" \
    --quad-runlog "$bin/monitor/quad_runlog" ${PLOTS_CHECK:+--check} || status=$?
fi
exit "$status"
