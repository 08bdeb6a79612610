#!/usr/bin/env bash
# GIVEN sdre_experiment's CSVs for the paper's three weight sets (a 0.5 s flight: the full 5 s
# takes too long under the sanitizers)
# WHEN deploy/plot.py experiment --check draws them
# THEN one valid PNG per weight set is written beside the CSVs and every plotted line equals
#      its CSV column; a sidecar with one value changed is caught by the checker.
# Usage: experiment_plots_test.sh SDRE_EXPERIMENT_BIN SOURCE_DIR
set -euo pipefail
bin="$1"; src="$2"; py="${PYTHON:-/usr/bin/python3}"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
sed 's/^\(  duration_s:\) 5 /\1 0.5 /' "$src/deploy/config/paper_experiment.pb.txt" >"$tmp/cfg.pb.txt"
grep -q '^  duration_s: 0.5 ' "$tmp/cfg.pb.txt" || { echo "FAIL: could not shorten the flight"; exit 1; }
"$bin" --config "$tmp/cfg.pb.txt" --out "$tmp/out" >/dev/null
"$py" "$src/deploy/plot.py" experiment "$tmp/out" --check
for w in q1_r100 q1_r1 q100_r1; do
  [ -s "$tmp/out/$w.png" ] || { echo "FAIL: $w.png not written"; exit 1; }
done
"$py" "$src/tests/plots/check_plots.py" experiment "$tmp/out" --sets 3
# The checker can fail: change one plotted value of one sidecar.
"$py" - "$tmp/out/q1_r1.png.json" <<'PY'
import json, sys
side = json.load(open(sys.argv[1]))
side["axes"][0]["lines"][0]["y"][10] += 1e-9
json.dump(side, open(sys.argv[1], "w"))
PY
if "$py" "$src/tests/plots/check_plots.py" experiment "$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: a changed plotted value passed the check"; exit 1
fi
grep -q 'MISMATCH' "$tmp/err" || { echo "FAIL: no MISMATCH message"; cat "$tmp/err"; exit 1; }
echo "PASS"
