#!/usr/bin/env python3
"""Tables of research/page_study.cpp outputs (README.md "Page and coder study").

    python3 research/page_summarize.py research/results/page_study_1e-3.tsv [...]
    python3 research/page_summarize.py --compact research/results/page_study_1e-*.tsv
    python3 research/page_summarize.py --speed research/results/page_speed_1e-3.tsv

Per family and bound: q-stream bytes of each coder and page variant as a sum and against
coder (a) on whole segments, the file-size ratio (the file with those q bytes, the trained
table and an index entry of 4 bytes per page: geomean over the family's scenes), decode
speed (sums over the family: q bytes / decode time, ns per value) and the slowest single
page of any file; 'MOTN' block bytes the same way.
"""
import collections
import math
import sys

INDEX_BYTES_PER_PAGE = 4  # a page's offset in the seek table (an estimate, not measured)


def load(paths):
    rows = []
    for p in paths:
        with open(p) as f:
            head = f.readline().rstrip("\n").split("\t")
            for line in f:
                v = line.rstrip("\n").split("\t")
                r = dict(zip(head, v))
                for k in ("file_bytes", "P", "bytes", "values", "streams", "table_bytes"):
                    r[k] = int(r[k])
                for k in ("decode_ns", "worst_stream_us"):
                    r[k] = float(r[k])
                rows.append(r)
    return rows


def geomean(xs):
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def main():
    rows = load(sys.argv[1:])
    groups = collections.OrderedDict()
    for r in rows:
        groups.setdefault((r["bound"], r["family"]), []).append(r)
    for (bound, fam), rs in groups.items():
        base = {r["scene"]: r for r in rs if r["study"] == "q" and r["variant"] == "a"}
        qsum = sum(r["bytes"] for r in base.values())
        fsum = sum(r["file_bytes"] for r in base.values())
        print(f"\n### {fam} at {bound}: {len(base)} scenes, files {fsum} B, q streams (a) {qsum} B "
              f"({100.0 * qsum / fsum:.1f} % of the files)\n")
        if qsum == 0:
            print("(every segment is a grid segment: no q values)")
            continue
        # q coders and pages
        print("| study | variant | P | q bytes | vs (a) | + table | file ratio (geomean) | MB/s | ns/value | slowest page, us |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        keys = collections.OrderedDict()
        for r in rs:
            if r["study"] in ("q", "page"):
                keys.setdefault((r["study"], r["variant"], r["P"]), []).append(r)
        for (study, variant, P), vs in keys.items():
            b = sum(r["bytes"] for r in vs)
            t = sum(r["table_bytes"] for r in vs)
            ratios = []
            for r in vs:
                a = base[r["scene"]]
                index = INDEX_BYTES_PER_PAGE * r["streams"] if study == "page" else 0
                ratios.append((r["file_bytes"] - a["bytes"] + r["bytes"] + r["table_bytes"] + index) / r["file_bytes"])
            ns = sum(r["decode_ns"] for r in vs)
            vals = sum(r["values"] for r in vs)
            speed = f"{b / ns * 1e3:.1f}" if ns > 0 else ""
            nsv = f"{ns / vals:.1f}" if ns > 0 else ""
            worst = max(r["worst_stream_us"] for r in vs)
            worst_s = f"{worst:.0f}" if worst > 0 else ""
            print(f"| {study} | {variant} | {P or 'seg'} | {b} | {100.0 * (b - qsum) / qsum:+.1f} % | {t} | "
                  f"{geomean(ratios):.4f} | {speed} | {nsv} | {worst_s} |")
        # MOTN
        mo = [r for r in rs if r["study"] == "motn"]
        if mo:
            whole = {r["scene"]: r for r in mo if r["variant"] == "whole"}
            wsum = sum(r["bytes"] for r in whole.values())
            print(f"\n'MOTN' stream ({len(whole)} scenes with parts): whole {wsum} B\n")
            print("| variant | B knots | bytes | vs whole | file ratio (geomean) |")
            print("|---|---|---|---|---|")
            mk = collections.OrderedDict()
            for r in mo:
                if r["variant"] != "whole":
                    mk.setdefault((r["variant"], r["P"]), []).append(r)
            for (variant, B), vs in mk.items():
                b = sum(r["bytes"] for r in vs)
                ratios = [(r["file_bytes"] - whole[r["scene"]]["bytes"] + r["bytes"] + INDEX_BYTES_PER_PAGE * r["streams"])
                          / r["file_bytes"] for r in vs]
                print(f"| {variant} | {B} | {b} | {100.0 * (b - wsum) / wsum:+.1f} % | {geomean(ratios):.4f} |")


def file_ratio(r, base):
    index = INDEX_BYTES_PER_PAGE * r["streams"] if r["study"] == "page" else 0
    return (r["file_bytes"] - base["bytes"] + r["bytes"] + r["table_bytes"] + index) / r["file_bytes"]


def compact():
    """The README's pivot tables: file ratio (geomean, and the largest file's in brackets) per
    family and bound for each (variant, P), slowest page per family at the timed bound,
    decode speeds, 'MOTN' blocks."""
    rows = load(sys.argv[2:])
    fams = []
    for r in rows:
        if (r["bound"], r["family"]) not in fams:
            fams.append((r["bound"], r["family"]))
    base = {(r["bound"], r["family"], r["scene"]): r for r in rows if r["study"] == "q" and r["variant"] == "a"}
    fams = [fb for fb in fams if sum(b["bytes"] for k, b in base.items() if k[:2] == fb) > 0]
    cells = collections.OrderedDict()
    for r in rows:
        if r["study"] not in ("q", "page"):
            continue
        b = base[(r["bound"], r["family"], r["scene"])]
        cells.setdefault((r["study"], r["variant"], r["P"]), collections.defaultdict(list))[(r["bound"], r["family"])].append(
            (file_ratio(r, b), r))
    head = " | ".join(f"{f} {b}" for b, f in fams)
    print(f"| study | variant | P | {head} | slowest page (us), per family at the timed bound |")
    print("|---|---|---|" + "---|" * len(fams) + "---|")
    for (study, variant, P), per in cells.items():
        vals = []
        worst = []
        for fb in fams:
            xs = per.get(fb, [])
            vals.append(f"{geomean([x for x, _ in xs]):.4f} ({max(x for x, _ in xs):.3f})" if xs else "")
            w = max((r["worst_stream_us"] for _, r in xs), default=0)
            if w > 0:
                worst.append(f"{fb[1]} {w:.0f}")
        print(f"| {study} | {variant} | {P or 'seg'} | " + " | ".join(vals) + f" | {', '.join(worst)} |")
    # decode speed (timed rows)
    print()
    print("| variant | P | " + " | ".join(f"{f} {b}: MB/s, ns/value" for b, f in fams) + " |")
    print("|---|---|" + "---|" * len(fams))
    for (study, variant, P), per in cells.items():
        out = []
        any_t = False
        for fb in fams:
            xs = [r for _, r in per.get(fb, [])]
            ns = sum(r["decode_ns"] for r in xs)
            if ns > 0:
                any_t = True
                out.append(f"{sum(r['bytes'] for r in xs) / ns * 1e3:.1f}, {ns / sum(r['values'] for r in xs):.1f}")
            else:
                out.append("")
        if any_t:
            print(f"| {variant} | {P or 'seg'} | " + " | ".join(out) + " |")
    # MOTN
    print()
    mf = []
    for r in rows:
        if r["study"] == "motn" and (r["bound"], r["family"]) not in mf:
            mf.append((r["bound"], r["family"]))
    whole = {(r["bound"], r["family"], r["scene"]): r for r in rows if r["study"] == "motn" and r["variant"] == "whole"}
    print("| 'MOTN' variant | B | " + " | ".join(f"{f} {b}: MOTN bytes, file ratio" for b, f in mf) + " |")
    print("|---|---|" + "---|" * len(mf))
    mk = collections.OrderedDict()
    for r in rows:
        if r["study"] == "motn" and r["variant"] != "whole":
            mk.setdefault((r["variant"], r["P"]), collections.defaultdict(list))[(r["bound"], r["family"])].append(r)
    for (variant, B), per in mk.items():
        out = []
        for fb in mf:
            xs = per.get(fb, [])
            w = sum(whole[(fb[0], fb[1], r["scene"])]["bytes"] for r in xs)
            b = sum(r["bytes"] for r in xs)
            ratios = [(r["file_bytes"] - whole[(fb[0], fb[1], r["scene"])]["bytes"] + r["bytes"] +
                       INDEX_BYTES_PER_PAGE * r["streams"]) / r["file_bytes"] for r in xs]
            out.append(f"{100.0 * (b - w) / w:+.1f} %, {geomean(ratios):.4f}")
        print(f"| {variant} | {B} | " + " | ".join(out) + " |")


def speed():
    """`page_study --speed` rows: per family decode MB/s (q bytes / time, sums), ns per value,
    speed against (a) on whole segments, and the slowest single stream (segment or page) of any file."""
    rows = [r for r in load(sys.argv[2:]) if r["study"] == "speed"]
    fams = []
    for r in rows:
        if (r["bound"], r["family"]) not in fams:
            fams.append((r["bound"], r["family"]))
    print("| variant | P | " + " | ".join(f"{f} {b}: MB/s, ns/value, x (a), slowest stream us" for b, f in fams) + " |")
    print("|---|---|" + "---|" * len(fams))
    keys = collections.OrderedDict()
    for r in rows:
        keys.setdefault((r["variant"], r["P"]), collections.defaultdict(list))[(r["bound"], r["family"])].append(r)
    ref = {fb: sum(r["decode_ns"] for r in keys[("a", 0)][fb]) / sum(r["values"] for r in keys[("a", 0)][fb]) for fb in fams}
    for (variant, P), per in keys.items():
        out = []
        for fb in fams:
            xs = per[fb]
            ns = sum(r["decode_ns"] for r in xs)
            nv = ns / sum(r["values"] for r in xs)
            out.append(f"{sum(r['bytes'] for r in xs) / ns * 1e3:.1f}, {nv:.1f}, {ref[fb] / nv:.2f}, "
                       f"{max(r['worst_stream_us'] for r in xs):.0f}")
        print(f"| {variant} | {P or 'seg'} | " + " | ".join(out) + " |")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--compact":
        compact()
    elif len(sys.argv) > 1 and sys.argv[1] == "--speed":
        speed()
    else:
        main()
