#!/usr/bin/env bash
# The README's first command: set up, build, fit the bundled sample log E1, draw the fit and put
# it on a report page.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
./build/concal fit data/logs/E1.csv --json out/E1_fit.json --csv out/E1_points.csv \
  --plot out/E1_fit.png
./build/concal report --fit out/E1_fit.json --title "E1, the bundled sample log" \
  -o out/E1_report.html
echo
echo "Wrote out/E1_fit.json, out/E1_points.csv, out/E1_fit.png and out/E1_report.html"
