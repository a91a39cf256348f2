#!/usr/bin/env bash
# Installs what is missing (scripts/deps.sh, the only place that installs anything),
# builds, and runs the whole test suite. Stages, in order (default: all of them):
#   unit      the Release build (-Werror), the WebAssembly runtime (web/build.sh) and every
#             ctest test (the browser tests among them: web/test/run.mjs in headless chromium,
#             and the Blender add-on's in Debian's blender)
#   fuzz      the libFuzzer target (clang) built and run over its seed corpus
#             (scripts/fuzz.sh runs it for real)
#   runtime   the runtime alone (format + Evaluator + C API, Eigen not even looked for)
#             on the golden files
#   asan      the format/decoder tests and the fuzz-corpus replay under
#             AddressSanitizer + UndefinedBehaviorSanitizer
#   nobench   the CLI without the baselines (PDEANIM_BUILD_BENCH=OFF, Draco not even looked
#             for): simulate, encode, decode and eval work, bench is not a command
# e.g. `bash scripts/test.sh unit asan`; `bash scripts/test.sh --list` names the stages.
set -euo pipefail
cd "$(dirname "$0")/.."
ALL_STAGES="unit fuzz runtime asan nobench"
if [ "${1:-}" = "--list" ]; then echo "$ALL_STAGES"; exit 0; fi
STAGES="${*:-$ALL_STAGES}"
for s in $STAGES; do
  case " $ALL_STAGES " in *" $s "*) ;; *) echo "test.sh: unknown stage '$s' (stages: $ALL_STAGES)" >&2; exit 2;; esac
done
bash scripts/deps.sh

stage_unit() {
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPDEANIM_WERROR=ON
  cmake --build build -j2
  bash web/build.sh  # web/dist/ for ctest's browser test (label web)
  ctest --test-dir build --output-on-failure -j2
}
stage_fuzz() {
  CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPDEANIM_BUILD_TOOLS=OFF >/dev/null
  cmake --build build-fuzz -j2 --target pdeanim_fuzz_reader
  build-fuzz/bin/pdeanim_fuzz_reader -runs=0 tests/fuzz/corpus
}
stage_runtime() {
  cmake -S . -B build-runtime -DCMAKE_BUILD_TYPE=Release -DPDEANIM_RUNTIME_ONLY=ON -DPDEANIM_WERROR=ON \
    -DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON >/dev/null
  cmake --build build-runtime -j2
  ctest --test-dir build-runtime --output-on-failure -L runtime
}
stage_asan() {
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPDEANIM_SANITIZE=ON -DPDEANIM_BUILD_TOOLS=OFF
  cmake --build build-asan -j2 --target pdeanim_safe_tests
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j2 -L safe
}
stage_nobench() {
  cmake -S . -B build-nobench -DCMAKE_BUILD_TYPE=Release -DPDEANIM_BUILD_BENCH=OFF -DPDEANIM_BUILD_TESTS=OFF \
    -DPDEANIM_WERROR=ON -DCMAKE_DISABLE_FIND_PACKAGE_draco=ON >/dev/null
  cmake --build build-nobench -j2 --target pdeanim
  local p=build-nobench/bin/pdeanim d=build-nobench/smoke
  rm -rf "$d"
  "$p" simulate --motion twist --rings 9 --sides 6 --frames 12 -o "$d" >/dev/null
  "$p" encode --mesh "$d/mesh.obj" --cache "$d/anim.pc2" --fps 60 -o "$d/a.pdeanim" --quiet
  "$p" decode "$d/a.pdeanim" -o "$d/a.pc2" >/dev/null
  "$p" eval "$d/a.pdeanim" --t 0.05 -o "$d/a.obj" >/dev/null
  if "$p" --help | grep -qE "^  (bench|bench-decode|demo) "; then echo "test.sh: bench commands without PDEANIM_BUILD_BENCH" >&2; exit 1; fi
  if "$p" bench x >/dev/null 2>&1; then echo "test.sh: pdeanim bench ran without PDEANIM_BUILD_BENCH" >&2; exit 1; fi
  echo "nobench: simulate, encode, decode, eval ok; no bench command"
}
for s in $STAGES; do
  echo "== test.sh: stage $s"
  "stage_$s"
done
