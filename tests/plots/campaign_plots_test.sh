#!/usr/bin/env bash
# GIVEN quadlab's cases.csv of a small deterministic campaign (2 weight sets x 2 laws x 4
# delays over 1 s, plus a second group)
# WHEN deploy/plot.py campaign --check draws it
# THEN one valid PNG per weight set is written beside the CSV, every plotted line equals its
# cases.csv rows and the theoretical margins are drawn; a sidecar with one value changed is
# caught by the checker.
# Usage: campaign_plots_test.sh QUADLAB_BIN SOURCE_DIR
set -euo pipefail
bin="$1"; src="$2"; py="${PYTHON:-/usr/bin/python3}"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/c.pb.txt" <<'SPEC'
name: "plots"
scenario { duration_s: 1 }
case_group {
  name: "sweep"
  weights { name: "q1_r1" q_diag: 1 r_diag: 1 }
  weights { name: "q100_r1" q_diag: 100 r_diag: 1 }
  delay_periods: [0, 2, 4, 6]
  must_pass: false
  criteria { max_final_attitude_norm: 1 }
}
case_group { name: "one" law: CONTROLLER_CLASSIC weights { name: "q1_r1" q_diag: 1 r_diag: 1 } }
SPEC
status=0
"$bin" --campaign "$tmp/c.pb.txt" --out "$tmp/out" >/dev/null || status=$?
[ "$status" = 0 ] || { echo "FAIL: quadlab exited $status"; exit 1; }
"$py" "$src/deploy/plot.py" campaign "$tmp/out" --check
for w in q1_r1 q100_r1; do
  [ -s "$tmp/out/campaign_$w.png" ] || { echo "FAIL: campaign_$w.png not written"; exit 1; }
done
"$py" "$src/tests/plots/check_plots.py" campaign "$tmp/out" --sets 2
# The margin lines are there (q100_r1: 3.7 ms for both laws at 1 kHz).
"$py" - "$tmp/out/campaign_q100_r1.png.json" <<'PY'
import json, sys
side = json.load(open(sys.argv[1]))
gids = {l["gid"] for ax in side["axes"] for l in ax["lines"]}
assert {"theory/classic", "theory/modified"} <= gids, gids
x = [l["x"][0] for ax in side["axes"] for l in ax["lines"] if l["gid"] == "theory/classic"]
assert all(3.6 < v < 3.8 for v in x), x
PY
# The checker can fail: change one plotted value of one sidecar.
"$py" - "$tmp/out/campaign_q1_r1.png.json" <<'PY'
import json, sys
side = json.load(open(sys.argv[1]))
(line,) = [l for l in side["axes"][1]["lines"] if l["gid"] == "sweep/modified/none/none/0"]
line["y"][2] *= 1.0 + 1e-12
json.dump(side, open(sys.argv[1], "w"))
PY
if "$py" "$src/tests/plots/check_plots.py" campaign "$tmp/out" 2>"$tmp/err"; then
  echo "FAIL: a changed plotted value passed the check"; exit 1
fi
grep -q 'MISMATCH' "$tmp/err" || { echo "FAIL: no MISMATCH message"; cat "$tmp/err"; exit 1; }
echo "PASS"
