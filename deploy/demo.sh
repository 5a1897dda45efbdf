#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine (packages), builds granular and runs the main job: two small
# studies (case A and case B, size spans 0 and 0.5, 150 grains, 30 % strain) run one after the
# other with `granular-worker run`. Progress on stderr; each study's results as JSON on stdout.
# Results and time series land in ${GRANULAR_DEMO_OUT:-demo-results}/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh >&2
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >&2
cmake --build build -j "$(nproc)" --target granular-worker >&2
out="${GRANULAR_DEMO_OUT:-demo-results}"
for study in docs/examples/small-study-A.json docs/examples/small-study-B.json; do
  ./build/worker/granular-worker run "$study" --out "$out"
done
