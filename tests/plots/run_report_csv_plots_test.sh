#!/usr/bin/env bash
# GIVEN a synthetic quad_runlog export (make_run_csv.py): states out of order and every 10th
#       only, two failsafe periods (the second to the last state), two swaps (one at a seq that
#       was not recorded), late samples, growing counters, a second vehicle
# WHEN deploy/plot.py run --csv-dir --check draws it
# THEN without --vehicle it refuses (two vehicles); with --vehicle 1 both figures match the
#      CSVs (two failsafe spans, two swaps); a failsafe flag changed after plotting is caught.
# Usage: run_report_csv_plots_test.sh SOURCE_DIR
set -euo pipefail
src="$1"; py="${PYTHON:-/usr/bin/python3}"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
"$py" "$src/tests/plots/make_run_csv.py" "$tmp/csv"
status=0
"$py" "$src/deploy/plot.py" run --csv-dir "$tmp/csv" --out "$tmp/out" 2>"$tmp/err" || status=$?
if [ "$status" != 1 ] || ! grep -q "states of vehicles 1, 2: choose one with --vehicle" "$tmp/err"; then
  echo "FAIL: two vehicles without --vehicle: exit $status"; cat "$tmp/err"; exit 1
fi
status=0
"$py" "$src/deploy/plot.py" run --csv-dir "$tmp/csv" --out "$tmp/out" --vehicle 3 2>"$tmp/err" || status=$?
if [ "$status" != 1 ] || ! grep -q "no state of vehicle 3 (recorded: 1, 2)" "$tmp/err"; then
  echo "FAIL: --vehicle 3: exit $status"; cat "$tmp/err"; exit 1
fi
"$py" "$src/deploy/plot.py" run --csv-dir "$tmp/csv" --out "$tmp/out" --vehicle 1 --check
# The checker reads vehicle 1 only: drop vehicle 2's rows for it.
awk -F, 'NR == 1 || $2 == 1' "$tmp/csv/states.csv" >"$tmp/s" && mv "$tmp/s" "$tmp/csv/states.csv"
"$py" "$src/tests/plots/check_plots.py" run "$tmp/csv" "$tmp/out" --swaps 2 | tee "$tmp/ok"
grep -q "2 swaps, 2 failsafe periods" "$tmp/ok" || { echo "FAIL: expected 2 failsafe periods"; exit 1; }
# Clear the failsafe flag of state 600 (inside the first period): the spans no longer match.
awk -F, -v OFS=, 'NR > 1 && $3 == 600 { $(NF - 2) = 0 } { print }' "$tmp/csv/states.csv" >"$tmp/s"
mv "$tmp/s" "$tmp/csv/states.csv"
if "$py" "$src/tests/plots/check_plots.py" run "$tmp/csv" "$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: a changed failsafe flag passed the check"; exit 1
fi
grep -q "failsafe spans" "$tmp/err" || { echo "FAIL: wrong mismatch"; cat "$tmp/err"; exit 1; }
echo "PASS"
