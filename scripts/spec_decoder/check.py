#!/usr/bin/env python3
"""Conformance check of spec/pdeanim-format.md: decodes each FILE with specdec.py (a decoder
written from the spec alone, see README.md) and with the reference CLI (`pdeanim decode`, the
source frame times, binary32 as PC2), and requires every position of every frame to be the same
binary32 value. Exit 1 on any difference or failure.

    python3 scripts/spec_decoder/check.py --pdeanim build/bin/pdeanim FILE.pdeanim...
"""
import argparse
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import specdec  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--pdeanim', required=True, help='the reference CLI')
    ap.add_argument('files', nargs='+')
    a = ap.parse_args()
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for path in a.files:
            name = os.path.basename(path)
            try:
                f = specdec.File(open(path, 'rb').read())
                ev = specdec.Evaluator(f, True)
                ref = os.path.join(tmp, name + '.pc2')
                subprocess.run([a.pdeanim, 'decode', path, '-o', ref], check=True, stdout=subprocess.DEVNULL)
                frames = specdec.read_pc2(ref)['frames']
                differ = 0
                for fr, want in enumerate(frames):
                    got = ev.eval(f.t_start + fr / f.fps)
                    differ += sum(1 for v in range(f.V) for ax in range(3) if got[v][ax] != want[v][ax])
                between = 0
                if f.flags & 8:  # 2.3 frame interpolation (§12.13): also between frames, near the ends and the cuts
                    ks = sorted({k for k in [0, f.F // 3, f.F - 2] + [c + d for c in f.cuts for d in (-1, 0, 1)]
                                 if 0 <= k <= f.F - 2})
                    times = [f.t_start + (k + u) / f.fps for k in ks for u in (0.25, 0.5)]
                    mid = os.path.join(tmp, name + '.mid.pc2')
                    subprocess.run([a.pdeanim, 'decode', path, '--times', ','.join(repr(t) for t in times), '-o', mid],
                                   check=True, stdout=subprocess.DEVNULL)
                    for t, want in zip(times, specdec.read_pc2(mid)['frames']):
                        got = ev.eval(t)
                        differ += sum(1 for v in range(f.V) for ax in range(3) if got[v][ax] != want[v][ax])
                    between = len(times)
                print('%s: %d frames + %d times between frames x %d vertices, %d values differ' %
                      (name, len(frames), between, f.V, differ))
                failed += differ > 0
            except Exception as e:  # a decode error is a failure of the check
                print('%s: FAILED: %s' % (name, e))
                failed += 1
    print('%d of %d files agree bit for bit' % (len(a.files) - failed, len(a.files)))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
