#!/usr/bin/env bash
# GIVEN missing, incomplete or malformed inputs
# WHEN deploy/plot.py is asked to draw them
# THEN it exits 1 (2 for bad usage) with an error that names the file and what is wrong, and
#      writes no PNG.
# Usage: bad_input_plots_test.sh SOURCE_DIR
set -euo pipefail
src="$1"
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
plot=("${PYTHON:-/usr/bin/python3}" "$src/deploy/plot.py")
fails=0
# expect STATUS SUBSTRING -- ARGS...
expect() {
  local status="$1" want="$2"; shift 3
  local got=0
  "${plot[@]}" "$@" >"$tmp/out" 2>"$tmp/err" || got=$?
  if [ "$got" != "$status" ] || ! grep -qF -- "$want" "$tmp/err"; then
    echo "FAIL: plot.py $* -> exit $got (want $status), stderr:"; cat "$tmp/err"
    echo "      expected it to contain: $want"
    fails=$((fails + 1))
  fi
}
header="t$(printf ',x%d' $(seq 1 12))$(printf ',u%d' $(seq 1 4))"
row() { printf '%s' "$1"; for _ in $(seq 1 16); do printf ',0.5'; done; echo; }

expect 2 "usage:" -- bogus
expect 2 "the following arguments are required: --out" -- run some.qlog
expect 1 "no such folder" -- experiment "$tmp/none"
mkdir "$tmp/empty"
expect 1 "no <weights>_classic.csv" -- experiment "$tmp/empty"
mkdir "$tmp/half"; { echo "$header"; row 0; } >"$tmp/half/w_classic.csv"
expect 1 "w_modified.csv is missing" -- experiment "$tmp/half"
mkdir "$tmp/col"; { echo "$header"; row 0; } >"$tmp/col/w_classic.csv"
{ echo "${header%,u4}"; echo "0$(printf ',0.5%.0s' $(seq 1 15))"; } >"$tmp/col/w_modified.csv"
expect 1 "w_modified.csv': missing column(s) u4" -- experiment "$tmp/col"
mkdir "$tmp/nan"; { echo "$header"; row 0; } >"$tmp/nan/w_classic.csv"
{ echo "$header"; row 0; row nan; } >"$tmp/nan/w_modified.csv"
expect 1 "w_modified.csv' line 3, column t: 'nan' is not a finite number" -- experiment "$tmp/nan"
mkdir "$tmp/text"; { echo "$header"; row 0; } >"$tmp/text/w_classic.csv"
{ echo "$header"; row abc; } >"$tmp/text/w_modified.csv"
expect 1 "line 2, column t: 'abc' is not a finite number" -- experiment "$tmp/text"
mkdir "$tmp/short"; { echo "$header"; row 0; } >"$tmp/short/w_classic.csv"
{ echo "$header"; echo "0,1,2"; } >"$tmp/short/w_modified.csv"
expect 1 "line 2: 3 fields, the header has 17" -- experiment "$tmp/short"
mkdir "$tmp/hdr"; { echo "$header"; row 0; } >"$tmp/hdr/w_classic.csv"; : >"$tmp/hdr/w_modified.csv"
expect 1 "w_modified.csv': empty file (expected a header row)" -- experiment "$tmp/hdr"
mkdir "$tmp/rows"; { echo "$header"; row 0; } >"$tmp/rows/w_classic.csv"
echo "$header" >"$tmp/rows/w_modified.csv"
expect 1 "w_modified.csv': no data rows" -- experiment "$tmp/rows"
expect 1 "no such folder (expected quad_runlog csv output)" -- run --csv-dir "$tmp/none" --out "$tmp/o"
expect 1 "states.csv': no such file" -- run --csv-dir "$tmp/empty" --out "$tmp/o"
expect 1 "no such run log" -- run "$tmp/none.qlog" --out "$tmp/o"
expect 1 "no such folder (expected quadlab --out)" -- campaign "$tmp/none"
expect 1 "cases.csv': no such file" -- campaign "$tmp/empty"
cheader="group,law,weights,jitter,loss,rep,delay_ms,cost,max_attitude_deviation,converging,theory_margin_ms"
mkdir "$tmp/cnan"; { echo "$cheader"; echo "g,classic,w,none,none,0,1,nan,0,1,3"; } >"$tmp/cnan/cases.csv"
expect 1 "cases.csv' line 2, column cost: 'nan' is not a finite number" -- campaign "$tmp/cnan"
mkdir "$tmp/cmargin"; { echo "$cheader"; echo "g,classic,w,none,none,0,1,2,0,1,x"; } >"$tmp/cmargin/cases.csv"
expect 1 "cases.csv' line 2, column theory_margin_ms: 'x' is not a number" -- campaign "$tmp/cmargin"
mkdir "$tmp/crows"; echo "$cheader" >"$tmp/crows/cases.csv"
expect 1 "cases.csv': no data rows" -- campaign "$tmp/crows"
if ls "$tmp"/*/*.png >/dev/null 2>&1 || ls "$tmp"/o/*.png >/dev/null 2>&1; then
  echo "FAIL: a PNG was written for bad input"; fails=$((fails + 1))
fi
[ "$fails" = 0 ] || { echo "$fails case(s) failed"; exit 1; }
echo "PASS"
