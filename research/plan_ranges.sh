#!/usr/bin/env bash
# Bytes of the streaming encoder and of plan + K ranges + join against encode, per scene
# of the shared families at one bound (the Encoder-at-scale issue's 1 % target).
#   research/plan_ranges.sh BIN BOUND OUT.tsv [K]
# Per scene: encode, encode --stream, plan + K ranges (whole segments, as even as they
# can be) + join; bytes, and each file's verified max error (encode --json / join --json).
set -euo pipefail
BIN=$1; BOUND=$2; OUT=$3; K=${4:-4}
S=$(cd "$(dirname "$0")/../.." && pwd)/shared/data
W=$(mktemp -d /tmp/plan_ranges.XXXXXX)
printf 'scene\tsegments\tencode_bytes\tstream_bytes\tjoin_bytes\tstream_over_encode\tjoin_over_encode\tjoin_max_error\tbound\n' > "$OUT"
for d in "$S"/pbd/*/ "$S"/articulated/*/; do
  n=$(basename "$d"); src="--mesh $d/mesh.obj --cache $d/anim.pc2"
  "$BIN" encode $src --max-error "$BOUND" -o "$W/$n.one.pdeanim" --quiet
  "$BIN" encode --stream $src --max-error "$BOUND" -o "$W/$n.stream.pdeanim" --quiet
  "$BIN" plan $src --max-error "$BOUND" -o "$W/$n.plan.pdeanim" --quiet
  ranges=$("$BIN" info "$W/$n.plan.pdeanim" --json | python3 -c '
import json, sys
s = json.load(sys.stdin)["segments"]; n = len(s); k = min(int(sys.argv[1]), n)
print(" ".join("%d:%d" % (s[i * n // k]["frame_begin"], s[(i + 1) * n // k - 1]["frame_end"]) for i in range(k)))' "$K")
  parts=""
  for r in $ranges; do
    "$BIN" encode --plan "$W/$n.plan.pdeanim" $src --frames "$r" -o "$W/$n.part_${r/:/_}.pdeanim" --quiet
    parts="$parts $W/$n.part_${r/:/_}.pdeanim"
  done
  "$BIN" join $parts -o "$W/$n.join.pdeanim" --json "$W/$n.join.json" --quiet
  python3 - "$n" "$W" "$ranges" >> "$OUT" <<'PY'
import json, os, sys
n, w, ranges = sys.argv[1], sys.argv[2], sys.argv[3].split()
size = lambda k: os.path.getsize(os.path.join(w, "%s.%s.pdeanim" % (n, k)))
j = json.load(open(os.path.join(w, n + ".join.json")))
one, st, jo = size("one"), size("stream"), size("join")
print("%s\t%d\t%d\t%d\t%d\t%.4f\t%.4f\t%.4g\t%.4g" % (n, j["segments"], one, st, jo, st / one, jo / one, j["max_error_abs"], j["bound_abs"]))
PY
  rm -f "$W/$n".*
done
rm -rf "$W"
python3 - "$OUT" <<'PY'
import math, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
fam = lambda n: "articulated" if any(k in n for k in ("upper", "lower")) else "PBD"
for f in ("PBD", "articulated"):
    r = [x for x in rows if fam(x[0]) == f]
    g = lambda i: math.exp(sum(math.log(float(x[i])) for x in r) / len(r))
    print("%s: %d scenes, geomean stream/encode %.4f, join/encode %.4f (worst %.4f), every join within its bound: %s" % (
        f, len(r), g(5), g(6), max(float(x[6]) for x in r), all(float(x[7]) <= float(x[8]) for x in r)))
PY
