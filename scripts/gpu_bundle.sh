#!/usr/bin/env bash
# Builds the CUDA-enabled executables for the H100 (sm_90) in build-gpu/ and copies them with their
# non-system shared libraries into .gpu/ (git-ignored), for the device machine (DEVELOPERS.md's GPU
# recipe). Usage: bash scripts/gpu_bundle.sh
# BUNDLE_VARIANTS="NAME:CMAKE_OPTION ..." also builds sph_bench with each option in build-gpu-NAME
# and copies it as .gpu/sph_bench_NAME (e.g. "fastdiv:-DCONCAL_CUDA_FAST_DIVISION=ON"), for the
# bench-variants part of scripts/gpu_session.sh ("bin=sph_bench_NAME,..."). Several options of one
# variant are separated by commas:
#   "fastdiv64:-DCONCAL_CUDA_FAST_DIVISION=ON,-DCMAKE_CUDA_FLAGS=-maxrregcount=64"
# BUNDLE_KEEP_PREVIOUS=NAME keeps the sph_bench of the bundle being replaced as .gpu/sph_bench_NAME,
# so one card call times the code before and after a change ("bin=sph_bench_NAME").
# BUNDLE_COMMITS="NAME:REV ..." builds sph_bench from commit REV (its tree exported with git archive
# into build-gpu-NAME-src, built in build-gpu-NAME) as .gpu/sph_bench_NAME: a new checkout, which
# has no earlier bundle to keep, gets the same before/after pair (e.g. "s28:6cd1a7e prev:3981ba0").
# The new bundle is put together in .gpu.tmp and moved over .gpu at the end: a call made while
# this runs still finds the previous bundle whole.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-gpu -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 -DCONCAL_CUDA=ON \
  > /dev/null
cmake --build build-gpu -j"$(nproc)" 2>&1 | grep -E "error|warning:" || true
rm -rf .gpu.tmp && mkdir -p .gpu.tmp/lib
if [[ -n "${BUNDLE_KEEP_PREVIOUS:-}" ]]; then
  cp .gpu/sph_bench .gpu.tmp/sph_bench_"$BUNDLE_KEEP_PREVIOUS"
fi
# BUNDLE_BINS="concal test_calibration ..." bundles only those: all of them with their libraries
# pass the 64 MiB a call may carry.
read -r -a bins <<< "${BUNDLE_BINS:-concal test_device test_bodies test_dem test_solver test_slump test_calibration sph_bench viscosity_study}"
for b in "${bins[@]}"; do cp build-gpu/"$b" .gpu.tmp/; done
for b in "${bins[@]}"; do
  ldd build-gpu/"$b" | awk '/=> \// {print $3}' |
    grep -v -E '/(libc|libm|libpthread|libdl|librt|ld-linux[^/]*)\.so' || true
done | sort -u | while read -r lib; do cp -L "$lib" .gpu.tmp/lib/; done
# PLplot loads its drivers and font files at run time: the svg driver and the fonts travel too
# (scripts/gpu_session.sh points PLPLOT_LIB and PLPLOT_DRV_DIR at them).
plplot_drivers=$(pkg-config --variable=drvdir plplot 2>/dev/null || echo /usr/lib/x86_64-linux-gnu/plplot5.15.0/drivers)
mkdir -p .gpu.tmp/plplot/drivers
cp "$plplot_drivers"/svg.so "$plplot_drivers"/svg.driver_info .gpu.tmp/plplot/drivers/
cp /usr/share/plplot5.15.0/{plstnd5.fnt,plxtnd5.fnt,cmap0_default.pal,cmap1_default.pal} .gpu.tmp/plplot/
# bench_variant NAME SRC [CMAKE_OPTION ...]: sph_bench from source tree SRC, built in
# build-gpu-NAME with the options, as .gpu/sph_bench_NAME.
bench_variant() {
  local name=$1 src=$2; shift 2
  cmake -S "$src" -B build-gpu-"$name" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CUDA_ARCHITECTURES=90 \
    -DCONCAL_CUDA=ON "$@" > /dev/null
  cmake --build build-gpu-"$name" -j"$(nproc)" --target sph_bench 2>&1 | grep -E "error|warning:" ||
    true
  cp build-gpu-"$name"/sph_bench .gpu.tmp/sph_bench_"$name"
}
for v in ${BUNDLE_VARIANTS:-}; do
  name=${v%%:*}
  IFS=, read -r -a options <<< "${v#*:}"
  bench_variant "$name" . "${options[@]}"
done
for v in ${BUNDLE_COMMITS:-}; do
  name=${v%%:*}
  rm -rf build-gpu-"$name"-src && mkdir -p build-gpu-"$name"-src
  git archive "${v#*:}" | tar -x -C build-gpu-"$name"-src
  bench_variant "$name" build-gpu-"$name"-src
done
rm -rf .gpu && mv .gpu.tmp .gpu
du -sh .gpu
