#!/usr/bin/env python3
"""Tables of research/load_bench.cpp runs (research/README.md, "Segment load speed").

    load_summarize.py BEFORE.tsv AFTER.tsv [AFTER2.tsv ...]

Per family (PBD: armadillo_*, bar_twist, bunny_drop, cloth_*; articulated: the rest) and
bound: the files' segment loads summed (every model segment once), the slowest segment
of any file, the 'MOTN' loads summed, each before -> after and the ratio; then the hashes
(every file must print the same in every run)."""
import sys
from collections import defaultdict

PBD = ("armadillo_", "bar_twist", "bunny_drop", "cloth_")


def load(path):
    rows = {}
    with open(path) as f:
        head = f.readline().rstrip("\n").split("\t")
        for line in f:
            r = dict(zip(head, line.rstrip("\n").split("\t")))
            rows[r["file"]] = r
    return rows


def key(name):
    scene, bound = name[: -len(".pdeanim")].rsplit("_", 1)
    return ("PBD" if scene.startswith(PBD) else "articulated", bound)


def main():
    runs = [load(p) for p in sys.argv[1:]]
    names = sorted(runs[0])
    for r in runs[1:]:
        for n in names:
            if r[n]["hash"] != runs[0][n]["hash"]:
                sys.exit(f"hash differs: {n}")
    print(f"same hash on all {len(names)} files in {len(runs)} runs\n")
    labels = [p.rsplit("/", 1)[-1] for p in sys.argv[1:]]
    print("| family | bound | files with model segments | " +
          " | ".join(f"segments ms ({l})" for l in labels) + " | " +
          " | ".join(f"worst segment ms ({l})" for l in labels) + " | " +
          " | ".join(f"MOTN ms ({l})" for l in labels) + " |")
    print("|" + "---|" * (3 + 3 * len(runs)))
    groups = defaultdict(list)
    for n in names:
        groups[key(n)].append(n)
    for (fam, bound) in sorted(groups, key=lambda k: (k[0] != "PBD", k[1])):
        files = [n for n in groups[(fam, bound)] if int(runs[0][n]["model"]) > 0]
        if not files:
            continue
        seg = [sum(float(r[n]["sum_us"]) for n in files) / 1e3 for r in runs]
        worst = [max(float(r[n]["worst_us"]) for n in files) / 1e3 for r in runs]
        motn = [sum(float(r[n]["motn_us"]) for n in files) / 1e3 for r in runs]

        def cells(v):
            return " | ".join(f"{x:.2f}" + ("" if i == 0 else f" ({v[0] / x:.2f}x)") for i, x in enumerate(v))

        print(f"| {fam} | {bound} | {len(files)} | {cells(seg)} | {cells(worst)} | {cells(motn)} |")


if __name__ == "__main__":
    main()
