#!/usr/bin/env bash
# The README's first command: set up, build, and fit the bundled sample log E1.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
./build/concal fit data/logs/E1.csv --json out/E1_fit.json --csv out/E1_points.csv
echo
echo "Wrote out/E1_fit.json and out/E1_points.csv"
