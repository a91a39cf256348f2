#!/usr/bin/env python3
"""Evaluator speed A/B: runs two builds of pdeanim_eval_bench alternately (3 rounds) on each
file, keeps each one's best us/eval, and checks that both decode to the same bits (hash).

    python3 research/eval_ab.py BENCH_A BENCH_B FILE.pdeanim... [--seconds 0.3]

Prints one row per file and the geometric mean of the speed-up per bound found in the file
names (e.g. 'scene.1e-03.pdeanim'). Exit 1 if any hash differs.
"""
import math
import re
import subprocess
import sys


def run(binary, path, seconds):
    out = subprocess.run([binary, '-s', str(seconds), path], capture_output=True, text=True, check=True).stdout.split()
    return float(out[3]), out[-1]  # us/eval, hash


def main():
    args = sys.argv[1:]
    seconds = 0.3
    if '--seconds' in args:
        i = args.index('--seconds')
        seconds = float(args[i + 1])
        del args[i:i + 2]
    a, b, files = args[0], args[1], args[2:]
    same = True
    by_bound = {}
    for f in files:
        ta = tb = float('inf')
        for _ in range(3):
            ua, ha = run(a, f, seconds)
            ub, hb = run(b, f, seconds)
            ta, tb = min(ta, ua), min(tb, ub)
        same &= ha == hb
        print(f'{f:60s} {ta:9.2f} {tb:9.2f} us  x{ta / tb:.2f}  {"same" if ha == hb else "DIFFERENT"}')
        m = re.search(r'1e-0\d', f)
        by_bound.setdefault(m.group(0) if m else '-', []).append(ta / tb)
    for bound, xs in sorted(by_bound.items()):
        print(f'{bound}: geomean x{math.exp(sum(map(math.log, xs)) / len(xs)):.2f} over {len(xs)} files')
    sys.exit(0 if same else 1)


if __name__ == '__main__':
    main()
