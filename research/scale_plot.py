#!/usr/bin/env python3
"""SVG plot of scripts/bench_scale.sh rows: encode time and peak RSS against vertex-frames, one
line per vertex count (no plotting library: the SVG is written by hand).

    python3 research/scale_plot.py scale.tsv scale.svg
"""
import csv
import math
import sys


def main():
    rows = list(csv.DictReader(open(sys.argv[1]), delimiter='\t'))
    by_v = {}
    for r in rows:
        by_v.setdefault(int(r['vertices']), []).append(r)
    W, H, M = 420, 300, 60
    colors = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e']
    out = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="11">'
           % (2 * W, H)]
    for panel, (key, label, scale) in enumerate((('encode_s', 'encode time, s', 1.0),
                                                 ('peak_rss_bytes', 'peak RSS, MB', 1e-6))):
        x0 = panel * W
        xs = [math.log10(float(r['vertex_frames'])) for r in rows]
        ys = [math.log10(max(float(r[key]) * scale, 1e-9)) for r in rows]
        xa, xb = math.floor(min(xs)), math.ceil(max(xs))
        ya, yb = math.floor(min(ys)), math.ceil(max(ys))
        if xb == xa: xb += 1
        if yb == ya: yb += 1
        px = lambda x: x0 + M + (x - xa) / (xb - xa) * (W - 2 * M)
        py = lambda y: H - M + (ya - y) / (yb - ya) * (H - 2 * M)
        out.append('<rect x="%d" y="%d" width="%d" height="%d" fill="none" stroke="#888"/>'
                   % (x0 + M, M, W - 2 * M, H - 2 * M))
        for e in range(xa, xb + 1):
            out.append('<text x="%.1f" y="%d" text-anchor="middle">1e%d</text>' % (px(e), H - M + 15, e))
        for e in range(ya, yb + 1):
            out.append('<text x="%d" y="%.1f" text-anchor="end">1e%d</text>' % (x0 + M - 4, py(e) + 4, e))
        out.append('<text x="%d" y="%d" text-anchor="middle">vertex-frames</text>' % (x0 + W // 2, H - 18))
        out.append('<text x="%d" y="%d" text-anchor="middle">%s</text>' % (x0 + W // 2, M - 10, label))
        for i, (v, rs) in enumerate(sorted(by_v.items())):
            rs = sorted(rs, key=lambda r: int(r['frames']))
            pts = ' '.join('%.1f,%.1f' % (px(math.log10(float(r['vertex_frames']))),
                                          py(math.log10(max(float(r[key]) * scale, 1e-9)))) for r in rs)
            c = colors[i % len(colors)]
            out.append('<polyline points="%s" fill="none" stroke="%s" stroke-width="2"/>' % (pts, c))
            out.append('<text x="%d" y="%d" fill="%s">%d vertices</text>' % (x0 + M + 6, M + 14 + 13 * i, c, v))
    out.append('</svg>')
    open(sys.argv[2], 'w').write('\n'.join(out) + '\n')


if __name__ == '__main__':
    main()
