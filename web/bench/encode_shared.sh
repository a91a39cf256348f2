#!/usr/bin/env bash
# Encodes the 19 shared scenes (../shared/data/{pbd,articulated}) at 1e-2, 1e-3 and 1e-4
# into OUT (default build/web_bench): the 57 files web/bench/run.mjs measures and checks.
# Skips files already there. usage: web/bench/encode_shared.sh [OUT] [DATA]
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT="${1:-build/web_bench}"
DATA="${2:-../shared/data}"
mkdir -p "$OUT"
for dir in "$DATA"/pbd/*/ "$DATA"/articulated/*/; do
  scene=$(basename "$dir")
  for e in 1e-2 1e-3 1e-4; do
    f="$OUT/$scene-$e.pdeanim"
    [ -f "$f" ] && continue
    build/bin/pdeanim encode --mesh "$dir/mesh.obj" --cache "$dir/anim.pc2" -o "$f" --max-error "$e" --quiet
    echo "$f"
  done
done
