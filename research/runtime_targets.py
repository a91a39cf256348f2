#!/usr/bin/env python3
"""The Runtime 3.0 targets (issue "Runtime 3.0") per family and bound, from `pdeanim bench-decode
--json` outputs: forward playback at 60 fps (worst call <= 2 ms, p99 <= 0.5 ms), random seeks
(worst <= 5 ms), warm evaluation x meshoptimizer's decode (geomean, target >= 1), forward playback
including loads x meshoptimizer (geomean, target >= 0.5), memory (default handle <= file + 64 B per
vertex), as counts of files that meet them and the worst values; and, for outputs of
`bench-decode --prefetch`, the playback targets with a worker prefetching ahead.

    python3 research/runtime_targets.py OUT.json...   (files named <scene>.pdeanim.1e-0X.pdeanim.json)
"""
import json
import math
import os
import re
import sys

PBD = {'armadillo_collide', 'armadillo_pile3', 'armadillo_pinned', 'bar_twist', 'bunny_drop', 'cloth_drape',
       'cloth_sphere'}


def geomean(xs):
    return math.exp(sum(math.log(max(x, 1e-12)) for x in xs) / len(xs))


def main():
    groups = {}
    for path in sys.argv[1:]:
        m = re.match(r'(.+)\.pdeanim\.(1e-0\d)\.pdeanim\.json$', os.path.basename(path))
        if not m:
            continue
        family = 'PBD' if m.group(1) in PBD else 'articulated'
        groups.setdefault((family, m.group(2)), []).append((m.group(1), json.load(open(path))))
    print('| family | bound | files | playback worst ≤ 2 ms | playback p99 ≤ 0.5 ms | seek worst ≤ 5 ms | '
          'largest worst playback call | largest worst seek | warm × meshopt | playback with loads × meshopt | '
          'memory ≤ file + 64 B/v |')
    print('|---|---|---|---|---|---|---|---|---|---|---|')
    table(groups, lambda d: d['playback_60fps'])
    # bench-decode --prefetch: the same playback in real time, a worker prefetching ahead.
    if all('playback_60fps_prefetch' in d for rows in groups.values() for _, d in rows):
        print()
        print('With `--prefetch` (real-time 60 fps, pdeanim_prefetch one segment ahead on a second thread):')
        print()
        print('| family | bound | files | playback worst ≤ 2 ms | playback p99 ≤ 0.5 ms | largest worst playback call |')
        print('|---|---|---|---|---|---|')
        for family in ('PBD', 'articulated'):
            for bound in ('1e-02', '1e-03', '1e-04'):
                rows = groups.get((family, bound))
                if not rows:
                    continue
                pw = [d['playback_60fps_prefetch']['worst_us'] / 1e3 for _, d in rows]
                pp = [d['playback_60fps_prefetch']['p99_us'] / 1e3 for _, d in rows]
                w = max(range(len(rows)), key=lambda i: pw[i])
                print('| %s | %s | %d | %d | %d | %.2f ms (%s) |' % (family, bound, len(rows), sum(v <= 2 for v in pw),
                                                                   sum(v <= 0.5 for v in pp), pw[w], rows[w][0]))


def table(groups, playback):
    for family in ('PBD', 'articulated'):
        for bound in ('1e-02', '1e-03', '1e-04'):
            rows = groups.get((family, bound))
            if not rows:
                continue
            pw = [playback(d)['worst_us'] / 1e3 for _, d in rows]
            pp = [playback(d)['p99_us'] / 1e3 for _, d in rows]
            sw = [d['seeks']['worst_us'] / 1e3 for _, d in rows]
            worst_p = max(range(len(rows)), key=lambda i: pw[i])
            worst_s = max(range(len(rows)), key=lambda i: sw[i])
            print('| %s | %s | %d | %d | %d | %d | %.1f ms (%s) | %.1f ms (%s) | %.3f | %.3f | %d |' % (
                family, bound, len(rows), sum(v <= 2 for v in pw), sum(v <= 0.5 for v in pp),
                sum(v <= 5 for v in sw), pw[worst_p], rows[worst_p][0], sw[worst_s], rows[worst_s][0],
                geomean([d['ratio_to_meshopt'] for _, d in rows]),
                geomean([d['playback_60fps']['ratio_to_meshopt'] for _, d in rows]),
                sum(d['memory_bytes_over_file_per_vertex'] <= 64 for _, d in rows)))


if __name__ == '__main__':
    main()
