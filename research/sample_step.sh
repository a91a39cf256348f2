#!/usr/bin/env bash
# The streaming encoder's static part from every N-th frame: bytes against encode (the
# encode_bytes column of research/plan_ranges.sh's table), per scene of the shared families.
#   research/sample_step.sh BIN BOUND PLAN_RANGES.tsv OUT.tsv "STEPS"
set -euo pipefail
BIN=$1; BOUND=$2; BASE=$3; OUT=$4; STEPS=${5:-"2 4 8"}
S=$(cd "$(dirname "$0")/../.." && pwd)/shared/data
W=$(mktemp -d /tmp/sample_step.XXXXXX)
printf 'scene\tstep\tencode_bytes\tstream_bytes\tratio\tcurve_splits\tgrid_segments\tmax_error\tbound\tseconds\n' > "$OUT"
for d in "$S"/pbd/*/ "$S"/articulated/*/; do
  n=$(basename "$d"); src="--mesh $d/mesh.obj --cache $d/anim.pc2"
  base=$(awk -v n="$n" '$1 == n {print $3}' "$BASE")
  for step in $STEPS; do
    "$BIN" plan $src --max-error "$BOUND" --sample-step "$step" -o "$W/p.pdeanim" --json "$W/p.json" --quiet 2>/dev/null
    "$BIN" encode --stream $src --max-error "$BOUND" --sample-step "$step" -o "$W/s.pdeanim" --json "$W/s.json" --quiet 2>/dev/null
    python3 - "$n" "$step" "$base" "$W" >> "$OUT" <<'PY'
import json, os, sys
n, step, base, w = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
p, s = json.load(open(w + "/p.json")), json.load(open(w + "/s.json"))
print("%s\t%d\t%d\t%d\t%.4f\t%d\t%d\t%.4g\t%.4g\t%.2f" % (n, step, base, s["bytes"], s["bytes"] / base, p["curve_splits"],
      s["grid_segments"], s["max_error_abs"], s["bound_abs"], s["encode_seconds"]))
PY
  done
done
rm -rf "$W"
python3 - "$OUT" <<'PY'
import math, sys
rows = [l.rstrip("\n").split("\t") for l in open(sys.argv[1])][1:]
fam = lambda n: "articulated" if any(k in n for k in ("upper", "lower")) else "PBD"
for f in ("PBD", "articulated"):
    for step in sorted({int(r[1]) for r in rows}):
        r = [x for x in rows if fam(x[0]) == f and int(x[1]) == step]
        if not r: continue
        g = math.exp(sum(math.log(float(x[4])) for x in r) / len(r))
        print("%s step %d: geomean stream/encode %.4f, worst %.4f, grid segments %d, within the bound: %s" % (
            f, step, g, max(float(x[4]) for x in r), sum(int(x[6]) for x in r), all(float(x[7]) <= float(x[8]) for x in r)))
PY
