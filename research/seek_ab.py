#!/usr/bin/env python3
"""Seek and playback times of `pdeanim bench-decode --json` runs of several builds
(research/README.md, "Segment load speed").

    seek_ab.py DIR LABEL...     # DIR/<scene>_<bound>.<LABEL>.json, the first LABEL the baseline

Per file and per family (PBD: armadillo_*, bar_twist, bunny_drop, cloth_*; articulated:
the rest): random seeks' median and worst, forward 60 fps playback's worst call (a
segment change), in ms, each build's and its ratio to the first (geomeans per family)."""
import glob
import json
import math
import os
import sys

PBD = ("armadillo_", "bar_twist", "bunny_drop", "cloth_")
FIELDS = (("seek median", ("seeks", "median_us")), ("seek worst", ("seeks", "worst_us")),
          ("playback worst", ("playback_60fps", "worst_us")))


def geomean(xs):
    return math.exp(sum(math.log(x) for x in xs) / len(xs))


def main():
    d, labels = sys.argv[1], sys.argv[2:]
    files = sorted({os.path.basename(p).split(".")[0] for p in glob.glob(os.path.join(d, "*.json"))})
    rows = {}
    for f in files:
        runs = []
        for l in labels:
            p = os.path.join(d, f"{f}.{l}.json")
            if not os.path.exists(p):
                break
            j = json.load(open(p))
            runs.append([j[a][b] / 1e3 for _, (a, b) in FIELDS])
        if len(runs) == len(labels):
            rows[f] = runs
    head = " | ".join(f"{n} ms: " + " / ".join(labels) for n, _ in FIELDS)
    print(f"| file | {head} |")
    print("|---|" + "---|" * len(FIELDS))
    for f, runs in rows.items():
        cells = []
        for i in range(len(FIELDS)):
            base = runs[0][i]
            cells.append(" / ".join(f"{r[i]:.2f}" if k == 0 else f"{r[i]:.2f} ({base / r[i]:.2f}x)"
                                    for k, r in enumerate(runs)))
        print(f"| {f} | " + " | ".join(cells) + " |")
    print()
    print("| family | files | " + " | ".join(f"{n}: geomean x vs {labels[0]} ({', '.join(labels[1:])})"
                                          for n, _ in FIELDS) + " |")
    print("|---|---|" + "---|" * len(FIELDS))
    for fam in ("PBD", "articulated"):
        fs = [f for f in rows if f.startswith(PBD) == (fam == "PBD")]
        if not fs:
            continue
        cells = []
        for i in range(len(FIELDS)):
            cells.append(", ".join(f"{geomean([rows[f][0][i] / rows[f][k][i] for f in fs]):.2f}"
                                   for k in range(1, len(labels))))
        print(f"| {fam} | {len(fs)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
