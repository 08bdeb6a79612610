#!/usr/bin/env bash
# Runs a latency campaign and draws its plots: installs the dependencies, builds, runs quadlab
# on ${CAMPAIGN:-deploy/config/paper_campaign.pb.txt} into ${OUT_DIR:-results/campaign} (results
# table on stdout; cases.csv, junit.xml, margins.csv), then deploy/plot.py campaign on it
# (campaign_<weights>.png beside the CSV). The plots are drawn whatever the verdict; the exit
# status is quadlab's (0 every must-pass case passed, 1 one failed, 2 bad spec, 3 runtime
# failure), or the plotter's if quadlab passed and the plotting failed.
#
# Environment: CAMPAIGN, OUT_DIR, BUILD_DIR, SKIP_BUILD=1 (use an existing build),
# QUAD_DDS_DOMAIN (REALTIME campaigns), PLOTS_CHECK=1 (also the plots' --check sidecars),
# QUAD_DDS_KEYSTORE / QUAD_DDS_INSECURE=1 (REALTIME campaigns: as deploy/run_system.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
if [ "${SKIP_BUILD:-0}" != "1" ]; then
  "$root/deploy/install_deps.sh"
  BUILD_DIR="$build" "$root/deploy/build.sh"
fi
out="${OUT_DIR:-$root/results/campaign}"
if [ "${QUAD_DDS_INSECURE:-0}" != "1" ]; then
  export QUAD_DDS_KEYSTORE="${QUAD_DDS_KEYSTORE:-$root/results/keystore}"
  bash "$root/deploy/make_keystore.sh" "$QUAD_DDS_KEYSTORE" >/dev/null
fi
status=0
"$build/services/lab/quadlab" --campaign "${CAMPAIGN:-$root/deploy/config/paper_campaign.pb.txt}" \
  --out "$out" || status=$?
if [ "$status" -ge 2 ]; then exit "$status"; fi
check=()
if [ "${PLOTS_CHECK:-0}" = "1" ]; then check=(--check); fi
plot_status=0
/usr/bin/python3 "$root/deploy/plot.py" campaign "$out" "${check[@]}" || plot_status=$?
if [ "$status" = 0 ]; then exit "$plot_status"; fi
exit "$status"
