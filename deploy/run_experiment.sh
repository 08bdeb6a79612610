#!/usr/bin/env bash
# The main job: installs the dependencies, builds, and reproduces section 5 of the paper
# (three weight sets x two methods). CSVs go to ${OUT_DIR:-results/paper}, with one PNG per
# weight set beside them (the paper's Figures 2-4: deploy/plot.py experiment).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/install_deps.sh"
"$root/deploy/build.sh"
"${BUILD_DIR:-$root/build}/services/experiment/sdre_experiment" \
  --config "${CONFIG:-$root/deploy/config/paper_experiment.pb.txt}" \
  --out "${OUT_DIR:-$root/results/paper}"
/usr/bin/python3 "$root/deploy/plot.py" experiment "${OUT_DIR:-$root/results/paper}"
