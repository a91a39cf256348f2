#!/usr/bin/env python3
"""Tables of the time-model study (pdeanim_time_study TSV rows) by family and bound.

  python3 research/time_summarize.py research/results/time_study.tsv [more.tsv ...]

Per family x bound x variant/prediction: the geometric mean over the scenes of
time_bytes / base time_bytes (same estimator), the geometric mean of the estimated file
bpvf, stored knots per curve per segment and pieces summed over the scenes, the largest
model error / bound and the failures. Scenes present with every variant only.
"""
import csv
import math
import sys
from collections import defaultdict

PBD = {"armadillo_collide", "armadillo_pile3", "armadillo_pinned", "bar_twist", "bunny_drop", "cloth_drape",
       "cloth_sphere"}


def gmean(xs):
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def main():
    rows = []
    for path in sys.argv[1:]:
        with open(path) as f:
            rows += list(csv.DictReader(f, delimiter="\t"))
    by = defaultdict(list)  # (family, bound, variant, pred) -> rows
    for r in rows:
        fam = "pbd" if r["scene"] in PBD else "articulated"
        by[(fam, float(r["bound"]), r["variant"], r["pred"])].append(r)
    for fam in ("pbd", "articulated"):
        for bound in sorted({k[1] for k in by if k[0] == fam}, reverse=True):
            keys = [k for k in by if k[0] == fam and k[1] == bound]
            scenes = set.intersection(*[{r["scene"] for r in by[k]} for k in keys])
            print(f"\n### {fam}, bound {bound:g} ({len(scenes)} scenes: {', '.join(sorted(scenes))})")
            print("| variant | prediction | time bytes vs base (geomean) | est. file bpvf (geomean) | "
                  "knots / curve-segment | pieces (sum) | time bytes (sum) | max err / bound | failures |")
            print("|---|---|---|---|---|---|---|---|---|")
            order = ["base", "H", "CR", "Hg", "CRg"]
            for k in sorted(keys, key=lambda k: (order.index(k[2]) if k[2] in order else 9, k[3])):
                rs = [r for r in by[k] if r["scene"] in scenes]
                ratio = gmean([float(r["vs_base"]) for r in rs])
                bpvf = gmean([float(r["est_bpvf"]) for r in rs])
                knots = sum(int(r["stored_knots"]) for r in rs)
                recs = sum(int(r["knot_records"]) for r in rs)
                pieces = sum(int(r["pieces"]) for r in rs)
                tb = sum(float(r["time_bytes"]) for r in rs)
                err = max(float(r["max_err_rel"]) for r in rs)
                fails = sum(int(r["failures"]) for r in rs)
                # knot_records of shared variants count groups; per curve-segment use base's records
                base_recs = sum(int(r["knot_records"]) for r in by[(fam, bound, "base", "format")] if r["scene"] in scenes)
                print(f"| {k[2]} | {k[3]} | {ratio:.3f} | {bpvf:.3f} | {knots / base_recs:.2f} | {pieces} | {tb:.0f} | "
                      f"{err:.4f} | {fails} |")


if __name__ == "__main__":
    main()
