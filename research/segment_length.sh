#!/bin/bash
# Segment length against rate, seek cost and memory (issue "Runtime 3.0", item 1: the length
# of the unit a seek decodes, chosen by measurement). Encodes the 19 shared scenes at each
# bound with `encode --max-segment L` for each L, and runs `bench-decode --json --prefetch`
# on every file. One TSV row per file on stdout.
#   research/segment_length.sh BIN OUTDIR "120 60 30" "1e-2 1e-3 1e-4" > research/results/segment_length.tsv
# Files named OUTDIR/<scene>_<bound>_L<L>.pdeanim are reused when present.
set -eu
BIN=$1; OUT=$2; LENGTHS=${3:-"120 60 30"}; BOUNDS=${4:-"1e-2 1e-3 1e-4"}
DATA=$(cd "$(dirname "$0")/../../shared/data" && pwd)
mkdir -p "$OUT"
printf 'family\tscene\tbound\tL\tbytes\tsegments\tplay_worst_us\tplay_p99_us\tprefetch_worst_us\tprefetch_p99_us\tseek_median_us\tseek_worst_us\tmemory_over_file_per_vertex\tratio_to_meshopt\n'
for L in $LENGTHS; do for b in $BOUNDS; do
  for d in "$DATA"/pbd/*/ "$DATA"/articulated/*/; do
    s=$(basename "$d"); fam=$(basename "$(dirname "$d")")
    f=$OUT/${s}_${b}_L$L.pdeanim
    [ -s "$f" ] || "$BIN" encode --mesh "$d/mesh.obj" --cache "$d/anim.pc2" --max-error "$b" --max-segment "$L" -o "$f" --quiet
    "$BIN" bench-decode "$f" --json --seconds 0.1 --prefetch > "$f.json"
    python3 - "$fam" "$s" "$b" "$L" "$f" <<'PY'
import json, os, sys
fam, s, b, L, f = sys.argv[1:]
d = json.load(open(f + '.json'))
p, q, k = d['playback_60fps'], d['playback_60fps_prefetch'], d['seeks']
info = os.path.getsize(f)
segs = d['evaluator_bytes_per_vertex_by_kind']['segments']
print('\t'.join(str(x) for x in [fam, s, b, L, info, segs, round(p['worst_us'], 1), round(p['p99_us'], 1),
      round(q['worst_us'], 1), round(q['p99_us'], 1), round(k['median_us'], 1), round(k['worst_us'], 1),
      round(d['memory_bytes_over_file_per_vertex'], 1), round(d['ratio_to_meshopt'], 4)]))
PY
  done; done; done
