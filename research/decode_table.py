#!/usr/bin/env python3
"""Tables of `pdeanim bench-decode --json` outputs (bench/results-decode.md, research/README.md
"Segment windows"): per file and per family x bound, the C API handle's bytes per vertex over the
file and its evaluations per second (random t, forward playback), for the default handle (whole
segments) and for the windowed one (--window-frames), plus the Evaluator's ratio to Draco.

    python3 research/decode_table.py OUT.json... [--files] [--json ALL.json]

Files are named <scene>.pdeanim.1e-0X.pdeanim(.json); the PBD scenes are those of ../shared/data/pbd.
--json writes every output as one list (bench/results-decode.json).
"""
import json
import math
import sys

PBD = {'armadillo_collide', 'armadillo_pile3', 'armadillo_pinned', 'bar_twist', 'bunny_drop', 'cloth_drape',
       'cloth_sphere'}


def geomean(xs):
    xs = [max(x, 1e-9) for x in xs]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float('nan')


def main():
    args = sys.argv[1:]
    per_file = '--files' in args
    if per_file:
        args.remove('--files')
    out_json = None
    if '--json' in args:
        i = args.index('--json')
        out_json = args[i + 1]
        del args[i:i + 2]
    rows = []
    for path in sorted(args):
        with open(path) as f:
            d = json.load(f)
        base = path.split('/')[-1]
        scene, bound = base.split('.pdeanim.')[0], base.split('.pdeanim.')[1][:5]
        rows.append((scene, bound, d))
    if out_json:
        with open(out_json, 'w') as f:
            json.dump([d for _, _, d in rows], f, indent=1)
    w = rows[0][2]['windowed']['window_frames'] if rows else 0
    head = ('| %s | bound | whole: B/v over file | ≤ 64 | random t /s | forward /s | window %d: B/v over file | ≤ 64 | '
            'random t /s | forward /s | ×Draco |')
    if per_file:
        print(head.replace(' ≤ 64 |', '') % ('scene', w))
        print('|---' * 9 + '|')
        for scene, bound, d in rows:
            x = d['windowed']
            print('| %s | %s | %.1f | %.0f | %.0f | %.1f | %.0f | %.0f | %.2f |' % (
                scene, bound, d['memory_bytes_over_file_per_vertex'], d['capi_evaluations_per_s_random'],
                d['capi_evaluations_per_s_forward'], x['memory_bytes_over_file_per_vertex'],
                x['capi_evaluations_per_s_random'], x['capi_evaluations_per_s_forward'], d['ratio_to_draco']))
        print()
    print(head % ('family', w))
    print('|---' * 12 + '|')
    for fam in ('PBD', 'articulated'):
        for bound in ('1e-02', '1e-03', '1e-04'):
            ds = [d for s, b, d in rows if b == bound and ((s in PBD) == (fam == 'PBD'))]
            if not ds:
                continue
            xs = [d['windowed'] for d in ds]
            print('| %s | %s | %.1f | %d of %d | %.0f | %.0f | %.1f | %d of %d | %.0f | %.0f | %.2f |' % (
                fam, bound, geomean([d['memory_bytes_over_file_per_vertex'] for d in ds]),
                sum(d['memory_bytes_over_file_per_vertex'] <= 64 for d in ds), len(ds),
                geomean([d['capi_evaluations_per_s_random'] for d in ds]),
                geomean([d['capi_evaluations_per_s_forward'] for d in ds]),
                geomean([x['memory_bytes_over_file_per_vertex'] for x in xs]),
                sum(x['memory_bytes_over_file_per_vertex'] <= 64 for x in xs), len(xs),
                geomean([x['capi_evaluations_per_s_random'] for x in xs]),
                geomean([x['capi_evaluations_per_s_forward'] for x in xs]),
                geomean([d['ratio_to_draco'] for d in ds])))
    total = sum(d['windowed']['memory_bytes_over_file_per_vertex'] <= 64 for _, _, d in rows)
    whole = sum(d['memory_bytes_over_file_per_vertex'] <= 64 for _, _, d in rows)
    print('\nFiles at most 64 B/vertex over the file: %d of %d whole, %d of %d with a %d-frame window.' % (
        whole, len(rows), total, len(rows), w))


if __name__ == '__main__':
    main()
