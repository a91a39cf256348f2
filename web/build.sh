#!/usr/bin/env bash
# Builds the pdeanim runtime (format/ + the Evaluator + the C API) as WebAssembly with
# Debian's emscripten, into web/dist/: pdeanim_wasm.js (the emscripten glue, an ES module
# factory) and pdeanim_wasm.wasm; web/src/pdeanim.js is the typed API over them.
# zstd's decoder and meshoptimizer's index codec are compiled from their Debian sources
# (web/fetch_sources.sh). Usage: web/build.sh [SRC_DIR]   (default build/web_src)
# PDEANIM_WASM_FLAGS adds compiler and linker flags (variants: -msimd128, -Oz, -flto, ...);
# PDEANIM_WASM_OUT / PDEANIM_WASM_OBJ put a variant's output and objects elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC="${1:-build/web_src}"
bash web/fetch_sources.sh "$SRC"
export NODE_PATH="${NODE_PATH:-/usr/share/nodejs}"  # Debian's emcc finds acorn only there
OUT="${PDEANIM_WASM_OUT:-web/dist}"
OBJ="${PDEANIM_WASM_OBJ:-build/web_obj}"
mkdir -p "$OUT" "$OBJ"
# xxhash: the header-only form of the system header (same version as the native build).
mkdir -p "$OBJ/include" && cp /usr/include/xxhash.h "$OBJ/include/xxhash.h"
# Optimization per part: the evaluation (runtime/ but the C API) runs per vertex and frame
# and is built for speed; the rest runs once per file or segment and is built for size
# (web/README.md, "Variants", measures the alternatives).
# PDEANIM_WASM_HOT_OPT / _COLD_OPT / _LINK_OPT override them.
HOT_OPT="${PDEANIM_WASM_HOT_OPT:--O3}"
COLD_OPT="${PDEANIM_WASM_COLD_OPT:--Oz}"
LINK_OPT="${PDEANIM_WASM_LINK_OPT:--O3}"
CFLAGS=(-ffp-contract=off -DNDEBUG -DXXH_INLINE_ALL ${PDEANIM_WASM_FLAGS:-})
STAMP="$HOT_OPT $COLD_OPT ${CFLAGS[*]}"
# Objects are rebuilt when the flags change or any header is newer than the last build.
if [ "$(cat "$OBJ/flags" 2>/dev/null)" != "$STAMP" ] || [ -n "$(find format runtime -name '*.h' -newer "$OBJ/flags" | head -1)" ]; then
  rm -f "$OBJ"/*.o
  echo "$STAMP" > "$OBJ/flags"
fi
INC=(-I. -I"$OBJ/include" -I"$SRC/zstd/lib" -I"$SRC/meshoptimizer/src")
# The runtime's sources: format/ minus the writer, runtime/ (the Evaluator and the C API).
CXX_SRC=($(ls format/*.cpp | grep -v '^format/writer.cpp$') $(ls runtime/*.cpp)
  "$SRC/meshoptimizer/src/indexcodec.cpp")
# zstd: the decoder only (one-shot ZSTD_decompress; no dictionary builder, no legacy formats).
Z="$SRC/zstd/lib"
C_SRC=("$Z/common/entropy_common.c" "$Z/common/error_private.c" "$Z/common/fse_decompress.c"
  "$Z/common/zstd_common.c" "$Z/common/xxhash.c" "$Z/decompress/huf_decompress.c" "$Z/decompress/zstd_ddict.c"
  "$Z/decompress/zstd_decompress.c" "$Z/decompress/zstd_decompress_block.c")
ZFLAGS=(-DZSTD_DISABLE_ASM -DZSTD_LEGACY_SUPPORT=0 -DZSTD_NO_TRACE -DZSTD_STRIP_ERROR_STRINGS=0 -DHUF_FORCE_DECOMPRESS_X1
  -DZSTD_FORCE_DECOMPRESS_SEQUENCES_SHORT -DZSTD_NO_INLINE)
objs=()
for f in "${CXX_SRC[@]}"; do
  o="$OBJ/$(echo "$f" | tr '/' '_').o"
  case "$f" in runtime/pdeanim_capi.cpp | runtime/decoder.cpp) opt="$COLD_OPT" ;; runtime/*) opt="$HOT_OPT" ;; *) opt="$COLD_OPT" ;; esac
  [ "$o" -nt "$f" ] || em++ -std=c++17 $opt "${CFLAGS[@]}" "${INC[@]}" -c "$f" -o "$o"
  objs+=("$o")
done
for f in "${C_SRC[@]}"; do
  o="$OBJ/$(basename "$f").o"
  [ "$o" -nt "$f" ] || emcc -Oz "${CFLAGS[@]}" "${ZFLAGS[@]}" -I"$Z" -I"$Z/common" -c "$f" -o "$o"
  objs+=("$o")
done
EXPORTS='["_malloc","_free","_pdeanim_result_string","_pdeanim_open_memory","_pdeanim_stream_create",
"_pdeanim_stream_feed","_pdeanim_stream_done","_pdeanim_vertex_count","_pdeanim_triangle_count",
"_pdeanim_segment_count","_pdeanim_triangles","_pdeanim_time_start","_pdeanim_time_end","_pdeanim_source_fps",
"_pdeanim_source_frames","_pdeanim_set_time_policy","_pdeanim_set_window_frames","_pdeanim_available",
"_pdeanim_evaluate","_pdeanim_prepare","_pdeanim_evaluate_range","_pdeanim_evaluate_error","_pdeanim_memory_bytes","_pdeanim_last_error","_pdeanim_close",
"_pdeanim_version_string"]'
em++ $LINK_OPT "${CFLAGS[@]}" "${objs[@]}" -o "$OUT/pdeanim_wasm.js" \
  -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createPdeanimModule -sENVIRONMENT=web,worker \
  -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=2GB -sFILESYSTEM=0 -sTOTAL_STACK=1MB \
  -sEXPORTED_FUNCTIONS="$(echo $EXPORTS | tr -d ' \n')" -sEXPORTED_RUNTIME_METHODS='["UTF8ToString","HEAPU8","HEAPF32","HEAPU32"]' \
  -sINCOMING_MODULE_JS_API='["wasmBinary","locateFile","instantiateWasm"]' -sABORTING_MALLOC=0
ls -l "$OUT"
