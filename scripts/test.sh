#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite:
#  1. the Release build, the WebAssembly runtime (web/build.sh) and every ctest test
#     (the browser tests among them: web/test/run.mjs in headless chromium);
#  2. the libFuzzer target (clang) built and run over its seed corpus;
#  3. the runtime alone (format + Evaluator + C API, Eigen not even looked for) on the
#     golden files;
#  4. the format/decoder tests and the fuzz-corpus replay under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
# The WebAssembly runtime (web/dist/) for ctest's browser test (label web).
bash web/build.sh
ctest --test-dir build --output-on-failure -j2
# The time-model study still builds (EXCLUDE_FROM_ALL; scripts/study/README.md).
cmake --build build -j2 --target pdeanim_time_study
# The libFuzzer target still builds (clang) and accepts its seed corpus (scripts/fuzz.sh
# runs it for real).
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPDEANIM_BUILD_TOOLS=OFF >/dev/null
cmake --build build-fuzz -j2 --target pdeanim_fuzz_reader
build-fuzz/bin/pdeanim_fuzz_reader -runs=0 tests/fuzz/corpus
# The runtime builds and runs without Eigen or any encoder code.
cmake -S . -B build-runtime -DCMAKE_BUILD_TYPE=Release -DPDEANIM_RUNTIME_ONLY=ON \
  -DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON >/dev/null
cmake --build build-runtime -j2
ctest --test-dir build-runtime --output-on-failure -L runtime
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPDEANIM_SANITIZE=ON -DPDEANIM_BUILD_TOOLS=OFF
cmake --build build-asan -j2 --target pdeanim_safe_tests
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j2 -L safe
