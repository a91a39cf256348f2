#!/usr/bin/env bash
# Encoder scale: encode time and peak resident memory against vertex count and frame
# count, on procedural bars (`pdeanim simulate --motion wave`). A benchmark to run and
# report, not a test.
#   scripts/bench_scale.sh [-b BOUND] [-v "RINGSxSIDES ..."] [-f "FRAMES ..."] [-e "ENCODE ARGS"]
#                          [-g GENERATOR] [-o OUT_DIR] [BIN]
# Defaults: bound 1e-3; 100x100 (10,002 vertices) and 200x200 (40,002 vertices) bars;
# 100, 200 and 400 frames; BIN build/bin/pdeanim. -e adds encode options (e.g. --stream);
# -g writes the inputs with research's pdeanim_scale_source (frame by frame: inputs larger
# than `simulate` can hold). Output: one tab-separated row per case (vertices, frames,
# vertex-frames, input bytes (float32), encode wall s, vertex-frames per s, peak RSS, RSS /
# input bytes, RSS / one 120-frame segment's float32 frames, file bytes), also in
# OUT_DIR/scale.tsv, and OUT_DIR/scale.svg (research/scale_plot.py).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BOUND=1e-3
SIZES="100x100 200x200"
FRAMES="100 200 400"
OUT=$(mktemp -d /tmp/bench_scale.XXXXXX)
EXTRA=""
GEN=""
while getopts "b:v:f:e:g:o:" opt; do
  case $opt in
    e) EXTRA=$OPTARG ;;
    g) GEN=$OPTARG ;;
    b) BOUND=$OPTARG ;;
    v) SIZES=$OPTARG ;;
    f) FRAMES=$OPTARG ;;
    o) OUT=$OPTARG ;;
    *) echo "usage: $0 [-b BOUND] [-v 'RINGSxSIDES ...'] [-f 'FRAMES ...'] [-e 'ENCODE ARGS'] [-g GENERATOR] [-o OUT_DIR] [BIN]" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
BIN=${1:-$ROOT/build/bin/pdeanim}
[ -x "$BIN" ] || { echo "bench_scale: no executable $BIN (build first)" >&2; exit 1; }
[ -x /usr/bin/time ] || { echo "bench_scale: needs GNU time (/usr/bin/time, Debian package 'time')" >&2; exit 1; }
mkdir -p "$OUT"
ROWS=$OUT/scale.tsv
printf 'vertices\tframes\tvertex_frames\tinput_bytes\tencode_s\tvertex_frames_per_s\tpeak_rss_bytes\trss_over_input\trss_over_segment\tfile_bytes\n' | tee "$ROWS"
for size in $SIZES; do
  rings=${size%x*}; sides=${size#*x}
  for frames in $FRAMES; do
    dir=$OUT/bar_${rings}x${sides}_$frames
    if [ -n "$GEN" ]; then
      "$GEN" "$rings" "$sides" "$frames" "$dir" > /dev/null
    else
      "$BIN" simulate --motion wave --rings "$rings" --sides "$sides" --frames "$frames" -o "$dir" > /dev/null
    fi
    # shellcheck disable=SC2086  # EXTRA is a list of options
    /usr/bin/time -f '%e %M' -o "$dir/time.txt" "$BIN" encode --mesh "$dir/mesh.obj" --cache "$dir/anim.pc2" \
      --max-error "$BOUND" -o "$dir/a.pdeanim" --quiet --json "$dir/report.json" $EXTRA
    read -r wall rss_kb < "$dir/time.txt"
    python3 - "$dir" "$frames" "$wall" "$rss_kb" <<'PY' | tee -a "$ROWS"
import json, os, sys
d, frames, wall, rss_kb = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
vertices = json.load(open(os.path.join(d, 'report.json')))['vertices']
vf = vertices * frames
inp = 12 * vf
seg = 12 * vertices * min(frames, 121)
rss = rss_kb * 1024
print('%d\t%d\t%d\t%d\t%.2f\t%.3g\t%d\t%.2f\t%.2f\t%d' % (vertices, frames, vf, inp, wall, vf / max(wall, 1e-9), rss,
                                                           rss / inp, rss / seg, os.path.getsize(os.path.join(d, 'a.pdeanim'))))
PY
    rm -f "$dir/anim.pc2"  # the inputs are the large part; the rows keep what was measured
  done
done
python3 "$ROOT/research/scale_plot.py" "$ROWS" "$OUT/scale.svg"
echo "bench_scale: rows in $ROWS, plot in $OUT/scale.svg" >&2
