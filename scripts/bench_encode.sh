#!/usr/bin/env bash
# Encoder speed and size on the shared scenes: per scene and bound the encode time
# (wall and CPU), vertex-frames per second of CPU time and the file size, then per family
# and bound the geomeans. Several binaries are run side by side (scene by scene, in turn),
# so their ratios come from the same machine load.
#   scripts/bench_encode.sh [-b "1e-2 1e-3 1e-4"] [-s "cloth_drape tony_lower"] [-t THREADS]
#                           [-o OUT_DIR] BIN [BIN...]
# Scenes are the folders of ../shared/data/{pbd,articulated} (all of them by default).
# Articulated PC2s have no frame rate: the encoder's 60 fps assumption is used for all.
# Output: one line per (binary, scene, bound) and the geomeans, tab-separated; the raw
# rows also go to OUT_DIR/rows.tsv.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DATA=$ROOT/../shared/data
BOUNDS="1e-2 1e-3 1e-4"
SCENES=""
THREADS=1
OUT=$(mktemp -d /tmp/bench_encode.XXXXXX)
while getopts "b:s:t:o:" opt; do
  case $opt in
    b) BOUNDS=$OPTARG ;;
    s) SCENES=$OPTARG ;;
    t) THREADS=$OPTARG ;;
    o) OUT=$OPTARG ;;
    *) echo "usage: $0 [-b BOUNDS] [-s SCENES] [-t THREADS] [-o OUT_DIR] BIN [BIN...]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge 1 ] || { echo "usage: $0 [-b BOUNDS] [-s SCENES] [-t THREADS] [-o OUT_DIR] BIN [BIN...]" >&2; exit 2; }
BINS=("$@")
mkdir -p "$OUT"
ROWS=$OUT/rows.tsv
: > "$ROWS"

dirs=()
for fam in pbd articulated; do
  for d in "$DATA/$fam"/*/; do
    d=${d%/}
    n=$(basename "$d")
    if [ -n "$SCENES" ] && ! grep -qw -- "$n" <<<"$SCENES"; then continue; fi
    dirs+=("$fam:$d")
  done
done

# Vertices and frames from the PC2 header (int32 numPoints at 16, numSamples at 28).
pc2Size() { od -An -t d4 -j 16 -N 16 "$1" | awk '{print $1 * $4}'; }

printf "bin\tfamily\tscene\tbound\tvertex_frames\twall_s\tcpu_s\tvf_per_cpu_s\tbytes\n"
for entry in "${dirs[@]}"; do
  fam=${entry%%:*}; d=${entry#*:}; n=$(basename "$d")
  vf=$(pc2Size "$d/anim.pc2")
  for e in $BOUNDS; do
    for i in "${!BINS[@]}"; do
      f=$OUT/$i.$n.$e.pdeanim
      /usr/bin/time -o "$OUT/time" -f "%e %U %S" "${BINS[$i]}" encode --mesh "$d/mesh.obj" --cache "$d/anim.pc2" \
        --max-error "$e" --threads "$THREADS" -o "$f" --quiet 2>/dev/null >/dev/null
      read -r wall user sys < <(tail -1 "$OUT/time")
      bytes=$(stat -c %s "$f")
      row=$(awk -v b="$i" -v fam="$fam" -v n="$n" -v e="$e" -v vf="$vf" -v w="$wall" -v u="$user" -v s="$sys" -v by="$bytes" \
        'BEGIN { c = u + s; if (c <= 0) c = 0.01; printf "%s\t%s\t%s\t%s\t%.0f\t%.2f\t%.2f\t%.4g\t%d", b, fam, n, e, vf, w, c, vf / c, by }')
      printf "%s\n" "$row" | tee -a "$ROWS"
    done
  done
done

echo
echo "geomeans per binary, family and bound (vf/s of CPU time; bytes; ratios to binary 0)"
printf "bin\tfamily\tbound\tscenes\tvf_per_cpu_s\tbytes\tspeed_ratio\tbytes_ratio\n"
awk -F'\t' '
  { k = $1 SUBSEP $2 SUBSEP $4; n[k]++; lv[k] += log($8); lb[k] += log($9)
    key = $2 SUBSEP $3 SUBSEP $4; if ($1 == 0) { v0[key] = $8; b0[key] = $9 }
    rv[k] += log($8); rb[k] += log($9); fam[$2] = 1; bnd[$4] = 1; bin[$1] = 1; row[NR] = $0 }
  END {
    for (r = 1; r <= NR; r++) { split(row[r], x, "\t"); key = x[2] SUBSEP x[3] SUBSEP x[4]; k = x[1] SUBSEP x[2] SUBSEP x[4]
      sr[k] += log(x[8] / v0[key]); sb[k] += log(x[9] / b0[key]) }
    for (b in bin) for (f in fam) for (e in bnd) { k = b SUBSEP f SUBSEP e; if (!(k in n)) continue
      printf "%s\t%s\t%s\t%d\t%.4g\t%.1f\t%.3f\t%.4f\n", b, f, e, n[k], exp(lv[k] / n[k]), exp(lb[k] / n[k]),
             exp(sr[k] / n[k]), exp(sb[k] / n[k]) }
  }' "$ROWS" | sort
echo "(files and rows: $OUT)"
