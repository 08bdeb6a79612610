#!/usr/bin/env bash
# Hot-standby takeover benchmark (not a test): RUNS (default 5) times, a 3 s real-time flight at
# 1 kHz with the default config (loop.deadline_periods 5, plant.failsafe_after_periods 20) and a
# primary (strength 100) and a standby (strength 50) flying the classic law, the primary
# SIGKILLed KILL_AT_S (default 1.5) seconds after it is in command; and, before each, the same
# flight with the primary alone (uninterrupted). Prints per run the plant's takeover figures
# (cycles without a control across the takeover, controls missing, failsafe entries) and the max
# attitude deviation max(|dphi|, |dtheta|, |dpsi|) of the trajectory against the uninterrupted
# flight, seq by seq. Target: no failsafe entry (fewer than 20 cycles without a control).
# Environment: BUILD_DIR (default build), QUAD_DDS_DOMAIN (default 219), OUT_DIR, RUNS, KILL_AT_S,
# CONFIG (default: a 3 s flight with every other field at its default), QUAD_DDS_KEYSTORE
# (DDS-Security keystore; default results/keystore, made on first use by deploy/make_keystore.sh)
# or QUAD_DDS_INSECURE=1 (without DDS-Security), as deploy/run_system.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
domain="${QUAD_DDS_DOMAIN:-219}"
runs="${RUNS:-5}"
kill_at="${KILL_AT_S:-1.5}"
out="${OUT_DIR:-$root/results/bench_takeover}"
mkdir -p "$out"
if [ "${QUAD_DDS_INSECURE:-0}" != "1" ]; then
  export QUAD_DDS_KEYSTORE="${QUAD_DDS_KEYSTORE:-$root/results/keystore}"
  bash "$root/deploy/make_keystore.sh" "$QUAD_DDS_KEYSTORE" >/dev/null
fi
config="${CONFIG:-$out/system.pb.txt}"
[[ -n "${CONFIG:-}" ]] || echo 'plant { duration_s: 3 }' >"$config"
common=(--config "$config" --domain "$domain" --profiles "$root/deploy/dds/quad_qos.xml")
plant="$build/services/plant/quad_plant"
ctl="$build/services/controller/quad_controller"

pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

# Max over the common seqs of the largest |difference| of phi, theta, psi (CSV columns 9, 11, 13).
deviation() {
  awk -F, 'NR == FNR { if (FNR > 1) { p[$1] = $9; t[$1] = $11; s[$1] = $13 } next }
           FNR > 1 && ($1 in p) {
             for (i = 0; i < 3; i++) {
               v = (i == 0 ? $9 - p[$1] : (i == 1 ? $11 - t[$1] : $13 - s[$1]))
               if (v < 0) v = -v
               if (v > m) m = v
             }
           }
           END { printf "%.3g", m }' "$1" "$2"
}

key() { grep -E "^$2=" "$1" | cut -d= -f2; }

echo "== takeover at 1 kHz: $runs runs, primary SIGKILLed ${kill_at} s into a 3 s flight (outputs in $out)"
echo "   DDS-Security: ${QUAD_DDS_KEYSTORE:-off (QUAD_DDS_INSECURE=1)}"
printf '%-4s %-12s %-26s %-16s %-16s %-10s %s\n' run takeovers cycles_without_control \
  controls_missing failsafe_entries in_command max_attitude_dev_rad
for i in $(seq 1 "$runs"); do
  d="$out/run$i"
  mkdir -p "$d"
  # Uninterrupted flight of the same law.
  "$ctl" "${common[@]}" --name reference >"$d/reference.out" 2>"$d/reference.err" &
  ref=$!; pids+=("$ref")
  "$plant" "${common[@]}" --trajectory "$d/reference.csv" >"$d/reference_plant.out" \
    2>"$d/reference_plant.err"
  kill -INT "$ref"; wait "$ref" || true
  # Primary and standby; the primary killed mid-flight.
  "$ctl" "${common[@]}" --name primary --ownership-strength 100 >"$d/primary.out" \
    2>"$d/primary.err" &
  primary=$!; pids+=("$primary")
  "$ctl" "${common[@]}" --name standby --ownership-strength 50 >"$d/standby.out" \
    2>"$d/standby.err" &
  standby=$!; pids+=("$standby")
  "$plant" "${common[@]}" --trajectory "$d/plant.csv" >"$d/plant.out" 2>"$d/plant.err" &
  pl=$!; pids+=("$pl")
  # The primary in command and the standby answering states (matched: it can take over).
  for _ in $(seq 1 300); do grep -q "'primary' in command from state" "$d/plant.err" && break; sleep 0.1; done
  for _ in $(seq 1 300); do grep -q 'answered by the classic law' "$d/standby.err" && break; sleep 0.1; done
  sleep "$kill_at"
  kill -9 "$primary"; wait "$primary" 2>/dev/null || true
  wait "$pl"
  kill -INT "$standby"; wait "$standby" || true
  printf '%-4s %-12s %-26s %-16s %-16s %-10s %s\n' "$i" "$(key "$d/plant.out" takeovers)" \
    "$(key "$d/plant.out" takeover_max_cycles_without_control)" \
    "$(key "$d/plant.out" controls_missing)" "$(key "$d/plant.out" failsafe_entries)" \
    "$(key "$d/plant.out" controller_in_command)" "$(deviation "$d/reference.csv" "$d/plant.csv")"
  printf '     reference: controls_missing %s, failsafe_entries %s\n' \
    "$(key "$d/reference_plant.out" controls_missing)" \
    "$(key "$d/reference_plant.out" failsafe_entries)"
done
