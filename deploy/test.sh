#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (packages), builds granular and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
# The fuzz targets (fuzz/), built with clang under the sanitizers, 20 s each: a crash fails.
bash deploy/fuzz.sh 20
