#!/usr/bin/env python3
"""Encodes every scene of the shared data families at one bound with extra encode flags
and prints per-scene sizes and the geometric mean of bits per vertex per frame per
family: the design-study runs of the Codec 2.0 notes.

    python3 research/encode_study.py BOUND TAG [pdeanim encode flags...]
    e.g. python3 research/encode_study.py 1e-3 p32 --parts 32

Environment: BIN (default build/bin/pdeanim), DATA (default ../shared/data),
FAMS (default "pbd articulated"), KEEP (a directory: keep each scene's file there as
FAMILY_SCENE.pdeanim, e.g. to re-measure the chunk coding of the same encodings)."""
import json, math, os, subprocess, sys

bound, tag, extra = sys.argv[1], sys.argv[2], sys.argv[3:]
data = os.environ.get('DATA', '../shared/data')
binary = os.environ.get('BIN', 'build/bin/pdeanim')
res = {}
for fam in os.environ.get('FAMS', 'pbd articulated').split():
    for s in sorted(os.listdir(f'{data}/{fam}')):
        d = f'{data}/{fam}/{s}'
        if not os.path.isdir(d):
            continue
        out = f"{os.environ['KEEP']}/{fam}_{s}.pdeanim" if os.environ.get('KEEP') else f'/tmp/encode_study_{tag}.pdeanim'
        cmd = [binary, 'encode', '--mesh', f'{d}/mesh.obj', '--cache', f'{d}/anim.pc2', '-o', out, '--max-error', bound, '--quiet', '--json', '-'] + extra
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print(fam, s, 'FAIL', p.stderr.strip()[:200])
            continue
        j = json.loads(p.stdout)
        res.setdefault(fam, []).append(j['bpvf'])
        k = j['bytes_per_kind']
        print(f"{fam:12s} {s:18s} parts {j['parts']:3d} grid {j.get('grid_segments', 0)} bpvf {j['bpvf']:7.3f} "
              f"err {j['max_error_rel']:.2e} motion {k['motion']:7d} coef {k['coefficients']:8d} "
              f"t {j['encode_seconds']:.1f}", flush=True)
for fam, v in res.items():
    print(f"GEOMEAN {tag} {fam} {bound}: {math.exp(sum(map(math.log, v)) / len(v)):.3f} (n={len(v)})")
