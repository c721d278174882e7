#!/usr/bin/env bash
# Issue 6's validation runs of the virtual slump, all at once on one GPU (they are small and
# latency-bound, so they share the card well): the seed's yield-stress table, the slump band and
# monotony in τy and density, the spread regime against Roussel & Coussot 2005 and its μp
# independence, and the hard cases. Each case writes NAME.json and NAME.log into $DIR; a summary
# table goes to $DIR/summary.txt (scripts/slump_summary.py). Runs on the device machine or locally:
#   DIR=out/validation BACKEND=cuda bash scripts/slump_validation.sh
# Env: BIN (concal), BACKEND, DP (slump-regime cases), DP_SPREAD (spread cases), MAX_WALL (s per
# run: a run that reaches it says so in its result), JOBS (runs at a time), ONLY (case names).
set -u
cd "$(dirname "$0")/.."
BIN=${BIN:-build/concal}
BACKEND=${BACKEND:-auto}
DP=${DP:-0.015}
DP_SPREAD=${DP_SPREAD:-0.01}
MAX_WALL=${MAX_WALL:-0}
JOBS=${JOBS:-16}
DIR=${DIR:-out/validation}
mkdir -p "$DIR"
# name | dp | options (the built-in scene: bi-viscosity, τy 400 Pa, μp 40 Pa·s, plateau 1e4 μp,
# ρ 2300 kg/m³, 5 s)
cases=(
  "tau400|$DP|"
  "tau200|$DP|--tau-y-Pa 200"
  "tau100|$DP|--tau-y-Pa 100"
  "tau1000|$DP|--tau-y-Pa 1000"
  "tau2000|$DP|--tau-y-Pa 2000"
  "tau5000|$DP|--tau-y-Pa 5000 --mu-max-Pas 4e6"
  "rho2000|$DP|--density-kgm3 2000"
  "rho2600|$DP|--density-kgm3 2600"
  "newtonian|$DP|--model newtonian --mu-p-Pas 40"
  "mu_low|$DP|--mu-p-Pas 2 --mu-max-Pas 2e4"
  "mu_high|$DP|--mu-p-Pas 1000 --mu-max-Pas 1e7"
  "spread130_mu5|$DP_SPREAD|--tau-y-Pa 130 --mu-p-Pas 5 --mu-max-Pas 5e4 --density-kgm3 2400 --t-end-s 8"
  "spread130_mu20|$DP_SPREAD|--tau-y-Pa 130 --mu-p-Pas 20 --mu-max-Pas 2e5 --density-kgm3 2400 --t-end-s 8"
  "spread52_mu5|$DP_SPREAD|--tau-y-Pa 52 --mu-p-Pas 5 --mu-max-Pas 5e4 --density-kgm3 2400 --t-end-s 8"
)
running=0
for c in "${cases[@]}"; do
  IFS='|' read -r name dp opts <<<"$c"
  if [ -n "${ONLY:-}" ] && ! [[ " $ONLY " == *" $name "* ]]; then continue; fi
  # shellcheck disable=SC2086
  OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} "$BIN" simulate-slump --backend "$BACKEND" --dp-m "$dp" \
    -q --max-wall-s "$MAX_WALL" $opts --json "$DIR/$name.json" >"$DIR/$name.log" 2>&1 &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait
python3 scripts/slump_summary.py "$DIR" | tee "$DIR/summary.txt"
