#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (packages), builds granular and runs the main job.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRANULAR_BUILD_BENCH=OFF
cmake --build build -j "$(nproc)" --target granular-worker
./build/worker/granular-worker demo "$@"
