#!/usr/bin/env bash
# The README's second command: set up, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
CONCAL_EXTRA_PACKAGES="chromium" bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
