#!/usr/bin/env bash
# Runs on the device machine (one call): GPU tests, CPU–CUDA parity, the verification suite on
# CUDA, and the benchmarks. Logs go to $OUT; every part has its own time limit so one hang does
# not cost the whole call. Parts are chosen with PARTS (default: all, in this order).
set -u
cd "$(dirname "$0")/.."
export LD_LIBRARY_PATH=$PWD/.gpu/lib
# PLplot's svg driver and font files, bundled by gpu_bundle.sh (the device machine has no PLplot).
if [ -d "$PWD/.gpu/plplot" ]; then
  export PLPLOT_LIB=$PWD/.gpu/plplot PLPLOT_DRV_DIR=$PWD/.gpu/plplot/drivers
fi
# Logs go to a scratch folder, packed into $OUT/results.tgz after every part: $OUT brings back 8
# files at most, and a call killed at its time limit still returns what finished.
RESULTS=${OUT:-/tmp/out}
OUT=$(mktemp -d)
mkdir -p "$RESULTS"
pack() { tar czf "$RESULTS/results.tgz" -C "$OUT" . ; }
G=.gpu
PARTS=${PARTS:-"info device bench concurrent solver verify slump"}
stamp() { echo "== $1 at $(date +%T) (elapsed ${SECONDS}s)" | tee -a "$OUT/timeline.txt"; }
for part in $PARTS; do
  stamp "$part"
  [ "$part" = pack ] && continue  # packed after every part anyway
  case $part in
    info)
      nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm --format=csv |
        tee "$OUT/gpu.txt" ;;
    device)
      timeout ${DEVICE_TIMEOUT:-60} $G/test_device 2>&1 | tee "$OUT/test_device.log" |
        grep -E "parity|OK|FAILED|PASSED|SKIPPED" ;;
    bench)  # the backend's defaults (cells of h, automatic threads per particle)
      timeout ${BENCH_TIMEOUT:-150} $G/sph_bench --backend cuda \
        ${BENCH_SIZES:-100000 1000000 4000000 16000000} 2>&1 | tee "$OUT/bench.log" ;;
    bench-variants)  # sph_bench with other options: entries "--opt,value,--opt,value" or
      # "default" (e.g. BENCH_VARIANTS="default --neighbour-list,0 --neighbour-skin,0 --lanes,2");
      # BENCH_VARIANT_SIZES and BENCH_VARIANT_TIMEOUT default to the bench part's. An entry
      # "bin=NAME,..." runs .gpu/NAME instead (another build of sph_bench, scripts/gpu_bundle.sh)
      for e in ${BENCH_VARIANTS:-default}; do
        bin=sph_bench
        if [ "${e#bin=}" != "$e" ]; then e=${e#bin=}; bin=${e%%,*}; e=${e#"$bin"}; e=${e#,}; fi
        args=""; [ "$e" != default ] && args=${e//,/ }
        echo "== $bin $args" | tee -a "$OUT/bench_variants.log"
        timeout ${BENCH_VARIANT_TIMEOUT:-${BENCH_TIMEOUT:-150}} $G/$bin --backend cuda $args \
          ${BENCH_VARIANT_SIZES:-${BENCH_SIZES:-100000 1000000 4000000 16000000}} 2>&1 |
          tee -a "$OUT/bench_variants.log"
      done ;;
    walls)  # the spread case (tau_y 130, mu_p 40, 2400 kg/m3, 8 s) on three wall setups of the
      # built-in scene: dynamic, extrapolated, and the plate extrapolated under a dynamic cone;
      # WALLS_LIFTS (default "0.12 2"), WALLS_DP (default 0.0075), frames at the end for the
      # lowest-row profile (docs/solver.md, "Walls without a gap")
      for setup in dynamic extrapolated mixed; do
        f=/tmp/slump_walls_$setup.toml
        cp data/scenes/slump.toml $f
        [ $setup != dynamic ] && sed -i 's/^gravity_ms2 = \(.*\)/gravity_ms2 = \1\nwall_pressure = "extrapolated"/' $f
        [ $setup = mixed ] && sed -i 's/^remove_when_clear = true/pressure = "dynamic"\nremove_when_clear = true/' $f
        for lift in ${WALLS_LIFTS:-0.12 2}; do
          n=walls_${setup}_lift${lift//./_}
          echo "== $n" | tee -a "$OUT/walls.log"
          timeout ${WALLS_TIMEOUT:-90} $G/concal simulate-slump --backend cuda --scene $f -q \
            --model bingham --tau-y-Pa 130 --mu-p-Pas 40 --density-kgm3 2400 \
            --dp-m ${WALLS_DP:-0.0075} --lift-speed-ms $lift --t-end-s 8 --rest-speed-ms 0 \
            --json "$OUT/$n.json" --out "$OUT/$n" --vtk-every-s 8 2>&1 | tee -a "$OUT/walls.log"
        done
      done ;;
    slump-variants)  # the slump scene with [solver] keys set: entries "key=value,..." or
      # "default" (e.g. SLUMP_VARIANTS="neighbour_lanes=1 neighbour_lanes=4 neighbour_list=false")
      for e in ${SLUMP_VARIANTS:-default}; do
        f=/tmp/slump_variant.toml
        cp data/scenes/slump.toml $f
        if [ "$e" != default ]; then
          for kv in ${e//,/ }; do
            sed -i "s/^\[solver\]/[solver]\n${kv%%=*} = ${kv#*=}/" $f
          done
        fi
        echo "== slump $e" | tee -a "$OUT/slump_variants.log"
        timeout ${SLUMP_VARIANT_TIMEOUT:-${SLUMP_TIMEOUT:-150}} $G/concal simulate-slump \
          --backend cuda --scene $f \
          --dp-m ${SLUMP_VARIANT_DP:-0.005} -q --profile ${SLUMP_VARIANT_ARGS-${SLUMP_ARGS:-}} \
          --json "$OUT/slump_variant_${e//[=,.]/_}.json" 2>&1 | tee -a "$OUT/slump_variants.log"
      done ;;
    bench-h)  # neighbour cells of h instead of 2h
      timeout ${BENCH_TIMEOUT:-150} $G/sph_bench --backend cuda --cells-per-support 2 \
        ${BENCH_H_SIZES:-100000 1000000 4000000} 2>&1 | tee "$OUT/bench_h.log" ;;
    cells)  # neighbour cells of 2h, h and 2h/3 (rows trimmed to the reach), one size
      for c in ${CELLS:-1 2 3}; do
        timeout ${BENCH_TIMEOUT:-150} $G/sph_bench --backend cuda --cells-per-support $c \
          ${CELLS_SIZES:-1000000} 2>&1 | tee -a "$OUT/bench_cells.log"
      done ;;
    smoothing)  # cost per neighbour: the box with fewer neighbours (h = F·√3·dp), cells of h
      for f in ${SMOOTHING:-0.75}; do
        timeout ${BENCH_TIMEOUT:-150} $G/sph_bench --backend cuda --cells-per-support 2 \
          --smoothing-factor $f ${CELLS_SIZES:-1000000} 2>&1 | tee -a "$OUT/bench_smoothing.log"
      done ;;
    lanes)  # threads per particle in the neighbour passes (1 = one thread each), one size
      for l in ${LANES:-1 2 4 8}; do
        timeout ${BENCH_TIMEOUT:-150} $G/sph_bench --backend cuda --lanes $l \
          ${LANES_SIZES:-100000} 2>&1 | tee -a "$OUT/bench_lanes.log"
      done ;;
    slump-smoothing)  # the slump scene at smoothing factors F (h = F·√3·dp): entries F or F@DP
      for e in ${SLUMP_SMOOTHING:-1.2 1.0}; do
        f=${e%@*}; dp=${SLUMP_SMOOTHING_DP:-0.01}; [[ $e == *@* ]] && dp=${e#*@}
        sed "s/^\[simulation\]/[simulation]\nsmoothing_factor = $f/" data/scenes/slump.toml \
          > "/tmp/slump_h_$f.toml"
        timeout ${SLUMP_SMOOTHING_TIMEOUT:-100} $G/concal simulate-slump --backend cuda \
          --scene "/tmp/slump_h_$f.toml" --dp-m $dp -q \
          --json "$OUT/slump_h_${f}_$dp.json" 2>&1 | tee -a "$OUT/slump_smoothing.log"
      done ;;
    base-solver)  # the GPU tests of the executables in $G/base (an earlier commit)
      OMP_NUM_THREADS=16 timeout ${TEST_TIMEOUT:-200} $G/base/test_solver \
        --gtest_filter="${TEST_FILTER:-*cuda*:*BackendParity*:*OnTheGpu*}" 2>&1 |
        tee "$OUT/test_solver_gpu_base.log" | grep -E "^\[  |error|front|cpu error" | grep -v "RUN" ;;
    ncu)  # Nsight Compute (hardware counters, clocks left alone) on the neighbour passes: the
      # tank's forces and no-slip launches, then the slump's CG kernels (sums_kernel).
      NCU=$(command -v ncu || ls /opt/nvidia/nsight-compute/*/ncu 2>/dev/null | head -1)
      echo "ncu: $NCU"
      # NCU_VARIANTS: sph_bench options per profile, entries "--opt,value,..." (as bench-variants)
      for e in ${NCU_VARIANTS:---neighbour-list,1 --neighbour-list,0}; do
        args=${e//,/ }
        f="$OUT/ncu_bench$(echo "$args" | tr -d ' -' | tr -c 'a-z0-9\n' '_').txt"
        timeout ${NCU_TIMEOUT:-150} $NCU --clock-control none --kernel-name regex:for_each_lanes \
          --launch-skip ${NCU_SKIP:-20} --launch-count ${NCU_COUNT:-2} --set full \
          $G/sph_bench --backend cuda --steps 20 $args ${NCU_SIZE:-1000000} > "$f" 2>&1
        echo "ncu: sph_bench $args"
        grep -E "for_each_lanes|Duration|Registers Per|Achieved Occupancy|Memory Throughput|L1/TEX Hit|L2 Hit|Compute \(SM\) Throughput|Avg. Active Threads|Avg. Not Predicated" \
          "$f" | head -40
      done
      timeout ${NCU_TIMEOUT:-150} $NCU --clock-control none --kernel-name regex:sums_kernel \
        --launch-skip ${NCU_SLUMP_SKIP:-400} --launch-count ${NCU_SLUMP_COUNT:-8} --set full \
        $G/concal simulate-slump --backend cuda --dp-m ${NCU_SLUMP_DP:-0.005} --t-end-s 0.05 -q \
        > "$OUT/ncu_slump.txt" 2>&1
      grep -E "sums_kernel|Duration|Registers Per|Achieved Occupancy|Memory Throughput" \
        "$OUT/ncu_slump.txt" | head -40 ;;
    concurrent)
      timeout 60 $G/sph_bench --backend cuda --concurrent 8 --steps 200 50000 2>&1 | tail -1 |
        tee -a "$OUT/bench.log" ;;
    solver)
      OMP_NUM_THREADS=16 timeout ${TEST_TIMEOUT:-200} $G/test_solver \
        --gtest_filter="${TEST_FILTER:-*cuda*:*BackendParity*:*OnTheGpu*}" 2>&1 |
        tee "$OUT/test_solver_gpu.log" | grep -E "^\[  |error|front|cpu error" | grep -v "RUN"
      # The body table's reduction on the card, where the bundle has it.
      if [ -x $G/test_bodies ]; then
        timeout ${BODIES_TEST_TIMEOUT:-60} $G/test_bodies --gtest_filter="*cuda*" 2>&1 |
          tee "$OUT/test_bodies_gpu.log" | grep -E "^\[  |error" | grep -v "RUN"
      fi
      # The slump's GPU tests (the wall-force pass on the card), where the bundle has them.
      if [ -x $G/test_slump ]; then
        timeout ${SLUMP_TEST_TIMEOUT:-30} $G/test_slump --gtest_filter="*cuda*" 2>&1 |
          tee "$OUT/test_slump_gpu.log" | grep -E "^\[  |error" | grep -v "RUN"
      fi ;;
    dem)  # the DEM's GPU tests (tests/test_dem.cpp: parity of the engine and its walls)
      timeout ${DEM_TEST_TIMEOUT:-120} $G/test_dem --gtest_filter="${DEM_TEST_FILTER:-*Gpu*:*cuda*}" \
        2>&1 | tee "$OUT/test_dem_gpu.log" | grep -E "^\[  |error" | grep -v "RUN" ;;
    calibration-tests)  # the calibration's GPU twin (tests/test_calibration.cpp, "*OnTheGpu")
      timeout ${CALIBRATION_TEST_TIMEOUT:-480} $G/test_calibration \
        --gtest_filter="${CALIBRATION_TEST_FILTER:-*OnTheGpu*}" 2>&1 |
        tee "$OUT/test_calibration_gpu.log" | grep -v -E "^\[ RUN" ;;
    verify)
      timeout ${VERIFY_TIMEOUT:-120} $G/concal verify --backend cuda --json "$OUT/verify_cuda.json" \
        ${VERIFY_CASES:-hydrostatic poiseuille-newtonian couette poiseuille-bingham-hbp poiseuille-bingham-biviscosity poiseuille-startup} \
        2>&1 | tee "$OUT/verify_cuda.log" ;;
    verify-implicit)
      timeout ${VERIFY_TIMEOUT:-120} $G/concal verify --backend cuda --viscosity-integration \
        implicit --json "$OUT/verify_cuda_implicit.json" ${VERIFY_IMPLICIT_CASES:-poiseuille-bingham-hbp \
        poiseuille-bingham-biviscosity poiseuille-startup stopped-block} 2>&1 |
        tee "$OUT/verify_cuda_implicit.log" ;;
    viscosity)
      # What accuracy costs for the Bingham channel on the card (bench/viscosity_study).
      timeout ${VISC_TIMEOUT:-240} $G/viscosity_study --backend cuda ${VISC_ARGS:-} 2>&1 |
        tee "$OUT/viscosity_study_cuda.log" ;;
    slump)
      # The virtual slump on the GPU: the seed's scene (τy = 400 Pa, bi-viscosity) at each dp.
      for dp in ${SLUMP_DPS:-0.02 0.01 0.005}; do
        # SLUMP_PROFILE="" for the wall time alone (--profile synchronises after every phase)
        timeout ${SLUMP_TIMEOUT:-150} $G/concal simulate-slump --backend cuda --dp-m $dp -q \
          ${SLUMP_PROFILE---profile} ${SLUMP_ARGS:-} --json "$OUT/slump_$dp.json" 2>&1 |
          tee -a "$OUT/slump.log"
      done ;;
    slump-runs)  # simulate-slump runs with their own arguments, entries separated by ';'
      # (e.g. SLUMP_RUNS="--dp-m 0.005 --rest-hold-s 100; --dp-m 0.005 --scene /tmp/s.toml"),
      # each under SLUMP_TIMEOUT, its JSON as slump_run<k>.json
      k=0
      IFS=';' read -ra runs <<< "${SLUMP_RUNS:-}"
      for a in "${runs[@]}"; do
        k=$((k + 1))
        echo "== slump run $k: $a" | tee -a "$OUT/slump_runs.log"
        # shellcheck disable=SC2086
        timeout ${SLUMP_TIMEOUT:-150} $G/concal simulate-slump --backend cuda -q $a \
          --json "$OUT/slump_run$k.json" 2>&1 | tee -a "$OUT/slump_runs.log"
      done ;;
    pump-runs)  # simulate-pump runs with their own arguments, entries separated by ';', each
      # under PUMP_TIMEOUT, its JSON and series as pump_run<k>.json / .csv
      k=0
      IFS=';' read -ra runs <<< "${PUMP_RUNS:-}"
      for a in "${runs[@]}"; do
        k=$((k + 1))
        echo "== pump run $k: $a" | tee -a "$OUT/pump_runs.log"
        # shellcheck disable=SC2086
        timeout ${PUMP_TIMEOUT:-200} $G/concal simulate-pump --backend cuda -q $a \
          --json "$OUT/pump_run$k.json" --series "$OUT/pump_run$k.csv" 2>&1 |
          tee -a "$OUT/pump_runs.log"
      done ;;
    calibrate)  # twin experiments: a slump run with known parameters (judged at arrest), then
      # calibrated back. CALIBRATE_TWINS: entries "NAME|simulate-slump args|slump or flow|
      # calibrate args" separated by ';'. The measured values are the truth run's: its slump (or
      # spread) at arrest, and with "flow" its T500. Truth args "@OTHER" reuse twin OTHER's truth.
      IFS=';' read -ra twins <<< "${CALIBRATE_TWINS:-}"
      for t in "${twins[@]}"; do
        IFS='|' read -r name truth measure cal <<< "$t"
        j="$OUT/twin_${name}_truth.json"
        if [ "${truth#@}" != "$truth" ]; then
          j="$OUT/twin_${truth#@}_truth.json"
        else
          echo "== twin $name: truth $truth" | tee -a "$OUT/calibrate.log"
          # shellcheck disable=SC2086
          timeout ${CALIBRATE_TRUTH_TIMEOUT:-150} $G/concal simulate-slump --backend cuda -q \
            --to-arrest $truth --json "$j" 2>&1 | tee -a "$OUT/calibrate.log"
        fi
        val() { grep -o "\"$1\": [-0-9.e+]*" "$j" | head -1 | awk '{print $2}'; }
        if [ "$measure" = flow ]; then
          spread=$(val spread_arrest_estimate_mm); [ -z "$spread" ] && spread=$(val spread_mm)
          target="--spread-mm $spread --t500-s $(val t500_s)"
        else
          slump=$(val slump_arrest_estimate_mm); [ -z "$slump" ] && slump=$(val slump_mm)
          target="--slump-mm $slump"
        fi
        echo "== twin $name: calibrate $target $cal" | tee -a "$OUT/calibrate.log"
        # shellcheck disable=SC2086
        timeout ${CALIBRATE_TIMEOUT:-400} $G/concal calibrate --backend cuda $target $cal \
          --json "$OUT/twin_${name}.json" --cache "$OUT/twin_${name}_cache.json" 2>&1 |
          tee -a "$OUT/calibrate.log"
      done ;;
    validate)
      # concal validate-slump: the whole suite in one process, one CUDA stream per case. At the
      # default 7.5 mm its 14 cases judged at arrest (40 s) outlast one call: pass --cases (3–4 of
      # them took 160–200 s on an H100) and keep to one suite per call (two at once ran slower
      # than one after the other).
      $G/concal validate-slump --backend cuda --max-wall-s ${VALIDATE_WALL:-400} \
        --json "$OUT/validate_slump.json" ${VALIDATE_ARGS:-} 2>&1 | tee "$OUT/validate_slump.log" ;;
    study)
      # concal study slump: the resolution table (solo runs, one after another).
      $G/concal study slump --backend cuda --dp-list-m ${STUDY_DPS:-0.02,0.015,0.0125} \
        --max-wall-s ${STUDY_WALL:-150} --json "$OUT/study_slump.json" ${STUDY_ARGS:-} 2>&1 |
        tee "$OUT/study_slump.log" ;;
    pictures)
      # The figures of the README and docs/plots.md: a slump to rest at 7.5 mm, the resolution
      # study, the seed's vane programme (weightless, 10 mm) and a slump calibration, each with
      # its JSON (redrawn as PNG off the card with `concal plot`) and an SVG drawn here; packed
      # after each, so a call cut short keeps what finished.
      $G/concal simulate-slump --backend cuda --dp-m ${PICTURE_DP:-0.0075} -q \
        --json "$OUT/slump.json" --plot "$OUT/slump.svg" 2>&1 | tee "$OUT/pictures.log"
      pack
      $G/concal study slump --backend cuda --dp-list-m ${PICTURE_STUDY_DPS:-0.025,0.02,0.015,0.01} \
        -q --json "$OUT/study.json" --plot "$OUT/study.svg" 2>&1 | tee -a "$OUT/pictures.log"
      pack
      timeout ${PICTURE_CALIBRATE_TIMEOUT:-200} $G/concal calibrate --slump-mm 230 --backend cuda \
        --dp-m 0.015 -q --json "$OUT/calibration.json" --plot "$OUT/calibration.svg" 2>&1 |
        tee -a "$OUT/pictures.log"
      pack
      timeout ${PICTURE_VANE_TIMEOUT:-200} $G/concal simulate-vane --backend cuda --dp-m 0.01 \
        --weightless -q --json "$OUT/vane.json" --log "$OUT/vane_log.csv" \
        --plot "$OUT/vane.svg" 2>&1 | tee -a "$OUT/pictures.log" ;;
    *) echo "unknown part $part" ;;
  esac
  pack
done
stamp done
pack
