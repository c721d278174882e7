#!/usr/bin/env bash
# Runs on the device machine (one call): GPU tests, CPU–CUDA parity, the verification suite on
# CUDA, and the benchmarks. Logs go to $OUT; the last lines are the summary table.
set -u
cd "$(dirname "$0")/.."
export LD_LIBRARY_PATH=$PWD/.gpu/lib
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
G=.gpu
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv | tee "$OUT/gpu.txt"
$G/test_device 2>&1 | tee "$OUT/test_device.log" | grep -E "parity|OK|FAILED|PASSED|SKIPPED" 
$G/sph_bench --backend cuda ${BENCH_SIZES:-100000 1000000 4000000 16000000} 2>&1 | tee "$OUT/bench.log"
$G/sph_bench --backend cuda --concurrent 8 --steps 200 50000 2>&1 | tail -1 | tee -a "$OUT/bench.log"
OMP_NUM_THREADS=16 timeout ${TEST_TIMEOUT:-300} $G/test_solver --gtest_filter="${TEST_FILTER:-*cuda*:BackendParity*}" 2>&1 |
  tee "$OUT/test_solver_gpu.log" | grep -E "^\[  |error|front|cpu error" | grep -v "RUN" 
$G/concal verify --backend cuda --json "$OUT/verify_cuda.json" ${VERIFY_CASES:-hydrostatic poiseuille-newtonian couette poiseuille-bingham-hbp poiseuille-bingham-biviscosity poiseuille-startup} 2>&1 | tee "$OUT/verify_cuda.log"
[ -n "${SKIP_SLUMP:-}" ] && exit 0
# The virtual slump on the GPU: the seed's scene (τy = 400 Pa, bi-viscosity) at decreasing dp.
for dp in ${SLUMP_DPS:-0.02 0.01 0.005}; do
  timeout ${SLUMP_TIMEOUT:-150} $G/concal simulate-slump --backend cuda --dp-m $dp -q \
    --json "$OUT/slump_$dp.json" 2>&1 | tee -a "$OUT/slump.log"
done
