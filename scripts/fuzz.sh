#!/usr/bin/env bash
# Fuzzes every file reader with libFuzzer: builds the targets with clang (ASan + UBSan) in
# build-fuzz/, then runs each for FUZZ_SECONDS (default 60) from the seed corpus (tests/bad_inputs,
# tests/fuzz/seeds, tests/fuzz/regressions and the bundled data). A crash leaves its input in
# build-fuzz/crashes/ and makes the script exit 1; fix the reader, then copy the input into
# tests/fuzz/regressions/ so that the FuzzReplay tests keep it fixed.
#   bash scripts/fuzz.sh [TARGET...]    targets: raw_log point_table vane_geometry fit_result
#                                       calibration_cache scene checkpoint (default: all)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
build=build-fuzz
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(raw_log point_table vane_geometry fit_result calibration_cache scene checkpoint)
command -v clang++ > /dev/null || { echo "fuzz.sh: clang++ is needed (apt-get install clang)" >&2; exit 1; }
cmake -S . -B $build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_COMPILER=clang -DCONCAL_CUDA=OFF -DCONCAL_FUZZ=ON -DCONCAL_BUILD_BENCH=OFF > /dev/null
cmake --build $build -j "$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")
mkdir -p $build/crashes
declare -A data=([raw_log]=data/logs [point_table]=data/logs [vane_geometry]=data/geometry
                 [scene]=data/scenes [fit_result]= [calibration_cache]= [checkpoint]=)
failed=0
for t in "${targets[@]}"; do
  corpus=$build/corpus/$t  # what the run adds; the seeds stay as they are
  mkdir -p "$corpus"
  echo "== fuzz_$t for ${seconds}s"
  if ! $build/fuzz_$t -max_total_time="$seconds" -max_len=65536 -print_final_stats=1 \
      -artifact_prefix=$build/crashes/$t- "$corpus" tests/bad_inputs tests/fuzz/seeds \
      tests/fuzz/regressions ${data[$t]} 2> $build/fuzz_$t.log; then
    failed=1
    echo "fuzz_$t: FOUND A CRASH (input in $build/crashes/, log $build/fuzz_$t.log)"
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" $build/fuzz_$t.log | tr '\n' ' '
  echo "coverage: $(grep -o 'cov: [0-9]*' $build/fuzz_$t.log | tail -1 | awk '{print $2}') edges"
done
exit $failed
