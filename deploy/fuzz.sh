#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang, AddressSanitizer and UndefinedBehaviorSanitizer
# (in build-fuzz/), and runs each for a bounded time over the committed corpus (fuzz/corpus/) and
# what it finds (build-fuzz/corpus-*). A crash, a leak or a sanitizer report fails the script;
# the input that caused it is left in build-fuzz/ (crash-*, leak-*), for a regression test.
#
#   bash deploy/fuzz.sh [SECONDS]   # seconds per target, default 30
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
mkdir -p build-fuzz
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DGRANULAR_FUZZ=ON -DGRANULAR_BUILD_TESTS=OFF -DGRANULAR_BUILD_BENCH=OFF > build-fuzz/build.log
cmake --build build-fuzz -j "$(nproc)" --target study_json_fuzz study_message_fuzz list_query_fuzz \
  archive_reader_fuzz >> build-fuzz/build.log
for target in study_json study_message list_query archive_reader; do
  mkdir -p "build-fuzz/corpus-$target"
  echo "fuzz: $target for $seconds s"
  LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp" \
  "./build-fuzz/fuzz/${target}_fuzz" -max_total_time="$seconds" -rss_limit_mb=2048 \
    -max_len=65536 -print_final_stats=1 -artifact_prefix=build-fuzz/ \
    "build-fuzz/corpus-$target" "fuzz/corpus/$target" 2>&1 | tail -n 12
done
