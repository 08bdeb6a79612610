#!/usr/bin/env bash
# GIVEN the whole system flown by deploy/run_system.sh over real Fast DDS (domain 180): classic
#       SDRE, a swap to modified and one back
# WHEN it runs with PLOTS=1 PLOTS_CHECK=1
# THEN run_timeline.png and run_latency.png are valid PNGs, every plotted line, swap mark,
#      failsafe span and loop event equals the quad_runlog CSV export, both swaps are drawn;
#      a run log that is not one is refused with quad_runlog's reason.
# Usage: run_report_plots_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; src="$2"; py="${PYTHON:-/usr/bin/python3}"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
if ! SKIP_BUILD=1 BUILD_DIR="$build" OUT_DIR="$tmp/run" QUAD_DDS_DOMAIN=180 DURATION_S=12 \
     SWAP_AT_S=0.5 SWAP_BACK_AT_S=0.5 PLOTS=1 PLOTS_CHECK=1 \
     "$src/deploy/run_system.sh" >"$tmp/run.out" 2>&1; then
  echo "FAIL: run_system.sh failed:"; cat "$tmp/run.out"
  for f in "$tmp"/run/*.log; do echo "== $f"; tail -20 "$f"; done
  exit 1
fi
grep -q "wrote $tmp/run/run_timeline.png" "$tmp/run.out" || { echo "FAIL: no timeline"; cat "$tmp/run.out"; exit 1; }
"$py" "$src/tests/plots/check_plots.py" run "$tmp/run/csv" "$tmp/run" --swaps 2
# The export's loop samples are what the latency CDFs hold: drop one and the check must fail.
sed -i '$d' "$tmp/run/csv/loop_samples.csv"
if "$py" "$src/tests/plots/check_plots.py" run "$tmp/run/csv" "$tmp/run" 2>"$tmp/err"; then
  echo "FAIL: a loop sample missing from the CSV passed the check"; exit 1
fi
grep -q MISMATCH "$tmp/err" || { echo "FAIL: no MISMATCH message"; cat "$tmp/err"; exit 1; }
# Not a run log: quad_runlog refuses it and plot.py passes its reason on.
head -c 300 /dev/urandom >"$tmp/random.qlog"
status=0
"$py" "$src/deploy/plot.py" run "$tmp/random.qlog" --out "$tmp/bad" \
  --quad-runlog "$build/services/monitor/quad_runlog" 2>"$tmp/err" || status=$?
if [ "$status" != 1 ] || ! grep -q "is not a run log" "$tmp/err"; then
  echo "FAIL: random bytes as a run log: exit $status"; cat "$tmp/err"; exit 1
fi
if ls "$tmp"/bad/*.png >/dev/null 2>&1; then echo "FAIL: PNG written for a bad run log"; exit 1; fi
echo "PASS"
