#!/usr/bin/env bash
# Fuzzes format/'s readers: builds tests/fuzz/fuzz_reader.cpp with clang (libFuzzer,
# AddressSanitizer, UBSan) in build-fuzz/ and runs it for DURATION seconds (default 600)
# in one process on a copy of the seed corpus (tests/fuzz/corpus/ is never modified).
# New interesting inputs collect in build-fuzz/corpus/, crashes and their inputs in
# build-fuzz/findings/. Fix a finding, then copy its input into tests/fuzz/corpus/ so
# that tests/format/test_format_fuzz_replay.cpp replays it in every build.
#
#   scripts/fuzz.sh [DURATION]
set -euo pipefail
cd "$(dirname "$0")/.."
DURATION="${1:-600}"
BUILD=build-fuzz

CC=clang CXX=clang++ cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPDEANIM_BUILD_TOOLS=OFF >/dev/null
cmake --build "$BUILD" -j2 --target pdeanim_fuzz_reader
mkdir -p "$BUILD/corpus" "$BUILD/findings"
cp -n tests/fuzz/corpus/* "$BUILD/corpus/" 2>/dev/null || true

echo "fuzz: running pdeanim_fuzz_reader for ${DURATION}s on $(ls "$BUILD/corpus" | wc -l) corpus files"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "$BUILD/bin/pdeanim_fuzz_reader" "$BUILD/corpus" \
    -max_total_time="$DURATION" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$BUILD/findings/" -print_final_stats=1
