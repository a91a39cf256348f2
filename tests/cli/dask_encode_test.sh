#!/usr/bin/env bash
# scripts/dask_encode.py on a Dask LocalCluster (Debian python3-distributed): plan, four
# ranges as Dask tasks on two worker processes, join; the joined file must decode and its
# verified error stay within the bound. A missing Dask fails (scripts/deps.sh installs it).
#   dask_encode_test.sh PDEANIM WORK_DIR
set -euo pipefail
P=$1; W=$2
rm -rf "$W"; mkdir -p "$W"
PY=""
for c in /usr/bin/python3 python3; do
  if "$c" -c "import distributed" >/dev/null 2>&1; then PY=$c; break; fi
done
[ -n "$PY" ] || { echo "no python3 with Dask's distributed (scripts/deps.sh installs python3-distributed)"; exit 1; }
"$P" simulate --motion wave --rings 21 --sides 8 --frames 81 --out-dir "$W/src" >/dev/null
"$PY" "$(dirname "$0")/../../scripts/dask_encode.py" --mesh "$W/src/mesh.obj" --cache "$W/src/anim.pc2" \
  --max-segment 20 --ranges 4 --workers 2 --pdeanim "$P" --work-dir "$W/work" -o "$W/joined.pdeanim" \
  --json "$W/report.json"
"$PY" - "$W/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["ranges"] == [[0, 20], [20, 40], [40, 60], [60, 80]], r["ranges"]
assert r["segments"] == 4, r
assert 0 < r["max_error_abs"] <= r["bound_abs"], r
PY
"$P" decode "$W/joined.pdeanim" -o "$W/joined.pc2" >/dev/null
echo "dask_encode: ok"
