#!/usr/bin/env python3
"""Markdown tables from pdeanim_skinning_study's TSV (stdout): per scene x bound the bpvf
estimate of each variant (for R and the B variants the better of pdeanim's part-count
candidates), per-family geometric means, and the residual RMS / max over the bound.

  python3 research/summarize.py run.tsv [--frame world|local] > table.md
"""
import math
import sys
from collections import defaultdict

FAMILY = {"armadillo_collide": "pbd", "armadillo_pile3": "pbd", "armadillo_pinned": "pbd", "bar_twist": "pbd",
          "bunny_drop": "pbd", "cloth_drape": "pbd", "cloth_sphere": "pbd"}


def main():
    args = sys.argv[1:]
    frame = "world"
    if "--frame" in args:
        i = args.index("--frame")
        frame = args[i + 1]
        del args[i:i + 2]
    col = "bpvf_" + frame
    best = {}  # (scene, variant, bound) -> row with the smallest bpvf over part counts
    order, variants, bounds = [], [], []
    for path in args:
        with open(path) as f:
            header = f.readline().rstrip("\n").split("\t")
            for line in f:
                r = dict(zip(header, line.rstrip("\n").split("\t")))
                if len(r) != len(header):
                    continue
                key = (r["scene"], r["variant"], float(r["bound"]))
                if r["scene"] not in order:
                    order.append(r["scene"])
                if r["variant"] not in variants:
                    variants.append(r["variant"])
                if key[2] not in bounds:
                    bounds.append(key[2])
                if key not in best or float(r[col]) < float(best[key][col]):
                    best[key] = r
    fam = lambda s: FAMILY.get(s, "articulated")
    for b in bounds:
        print(f"\n### bound {b:g} x frame-0 bbox diagonal — bpvf ({frame}-frame residual)\n")
        print("| scene | V | F | " + " | ".join(f"{v} bpvf" for v in variants) +
              " | " + " | ".join(f"{v} rms/max" for v in variants if v != "R0") + " | B parts | B fit s |")
        print("|---|---:|---:|" + "---:|" * len(variants) + "---:|" * (len(variants) - 1) + "---:|---:|")
        logs = defaultdict(lambda: defaultdict(list))
        for s in order:
            rows = [best.get((s, v, b)) for v in variants]
            if any(r is None for r in rows):
                continue
            for v, r in zip(variants, rows):
                logs[fam(s)][v].append(math.log(float(r[col])))
                logs["all"][v].append(math.log(float(r[col])))
            rb = best[(s, "B", b)] if (s, "B", b) in best else rows[1]
            print(f"| {s} | {rows[0]['V']} | {rows[0]['F']} | " +
                  " | ".join(f"{float(r[col]):.3f}" for r in rows) + " | " +
                  " | ".join(f"{float(r['rms_over_bound']):.2f}/{float(r['max_over_bound']):.1f}"
                             for v, r in zip(variants, rows) if v != "R0") +
                  f" | {rb['parts']} | {float(rb['fit_s']):.1f} |")
        wins = []
        for v in variants:
            if v in ("R0", "R"):
                continue
            n = [s for s in order if (s, v, b) in best and (s, "R", b) in best]
            w = [s for s in n if float(best[(s, v, b)][col]) < float(best[(s, "R", b)][col])]
            wins.append(f"{v} < R on {len(w)}/{len(n)} scenes")
        for f_ in ("pbd", "articulated", "all"):
            if not logs[f_]:
                continue
            g = {v: math.exp(sum(x) / len(x)) for v, x in logs[f_].items()}
            rel = " ".join(f"{v}/R={g[v] / g['R']:.3f}" for v in variants if v not in ("R0", "R") and v in g)
            print(f"| **geomean {f_}** (n={len(logs[f_]['R'])}) | | | " +
                  " | ".join(f"**{g[v]:.3f}**" for v in variants) + " | " +
                  " | ".join("" for v in variants if v != "R0") + f" | {rel} | |")
        print("\n" + "; ".join(wins) + ".")


if __name__ == "__main__":
    main()
