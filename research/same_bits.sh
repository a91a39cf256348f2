#!/usr/bin/env bash
# Hashes what a behaviour-neutral change must leave alone: encoded files, decoded PC2,
# an eval OBJ and info --json of five inputs at 1e-2 and 1e-3 (plus --parts 0 --no-grid
# and paper mode), and the decode of every golden file. Run it with the binary before
# and after the change and diff the two outputs.
#   research/same_bits.sh build/bin/pdeanim OUT_DIR > hashes.txt
set -euo pipefail
P=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); O=$2
ROOT=$(cd "$(dirname "$0")/.." && pwd); S=$ROOT/../shared/data
mkdir -p "$O"; cd "$O"
"$P" simulate --motion twist -o twist >/dev/null 2>&1
for sc in twist:$O/twist pbd/bar_twist:$S/pbd/bar_twist pbd/cloth_drape:$S/pbd/cloth_drape \
          art/tony_lower:$S/articulated/tony_lower art/merman_upper:$S/articulated/merman_upper; do
  n=${sc%%:*}; d=${sc#*:}; n=${n//\//_}
  for e in 1e-2 1e-3; do
    "$P" encode --mesh "$d/mesh.obj" --cache "$d/anim.pc2" -o "$n.$e.pdeanim" --max-error "$e" >/dev/null 2>&1
    "$P" decode "$n.$e.pdeanim" -o "$n.$e.dec.pc2" >/dev/null 2>&1
    "$P" eval "$n.$e.pdeanim" --t 0.3717 -o "$n.$e.eval.obj" >/dev/null 2>&1
    "$P" info "$n.$e.pdeanim" --json > "$n.$e.info.json" 2>&1
  done
done
"$P" encode --mesh twist/mesh.obj --cache twist/anim.pc2 -o twist.nogrid.parts0.pdeanim --parts 0 --no-grid \
  --max-error 1e-3 >/dev/null 2>&1
"$P" encode --mesh twist/mesh.obj --cache twist/anim.pc2 -o twist.paper.pdeanim --mode paper --max-error 1e-3 \
  >/dev/null 2>&1 || true
for g in "$ROOT"/tests/data/v*/*.pdeanim; do
  b=$(basename "$(dirname "$g")")_$(basename "$g" .pdeanim)
  "$P" decode "$g" -o "golden_$b.pc2" >/dev/null 2>&1 || echo "fail $g"
done
sha256sum ./*.pdeanim ./*.pc2 ./*.obj ./*.json | sort -k2
