#!/bin/bash
# The monitor's resident memory before and after samples of many vehicle ids
# (docs/benchmarks.md, Monitor memory per vehicle). Environment: BUILD_DIR (default build),
# MONITOR (default $BUILD_DIR/services/monitor/quad_monitor), QUAD_DDS_DOMAIN (default 153),
# IDS (ids per topic, default 10: Fast DDS's default max_instances per reader), CONFIG_EXTRA
# (more monitor { } fields, e.g. "max_vehicles: 4").
set -euo pipefail
BUILD_DIR=${BUILD_DIR:-build}
MONITOR=${MONITOR:-$BUILD_DIR/services/monitor/quad_monitor}
DOMAIN=${QUAD_DDS_DOMAIN:-153}
IDS=${IDS:-10}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf 'plant { mode: PLANT_LOCKSTEP }\nmonitor { every_nth_cycle: 1 %s }\n' "${CONFIG_EXTRA:-}" \
  > "$dir/monitor.pb.txt"
"$MONITOR" --domain "$DOMAIN" --config "$dir/monitor.pb.txt" --log "$dir/m.qlog" \
  > "$dir/out" 2> "$dir/err" &
pid=$!
sleep 3
before=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
"$BUILD_DIR/bench/fake_vehicles" --domain "$DOMAIN" --ids "$IDS" > /dev/null
sleep 1
after=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
kill -INT "$pid"
wait "$pid" || true
echo "rss_before_kb=$before"
echo "rss_after_kb=$after"
grep -E '^(vehicles|max_vehicles|vehicles_refused|vehicles_refused_samples)=' "$dir/out" || true
