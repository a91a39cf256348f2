#!/usr/bin/env python3
"""Encode one large animation as Dask tasks: pdeanim plan, one `pdeanim encode --plan P
--frames A:B` per range of whole segments, pdeanim join.

Each task is a plain subprocess call of the pdeanim CLI, so any Dask cluster whose
workers see the same files (a shared directory) runs it; without --scheduler the script
starts a LocalCluster on this machine.

  scripts/dask_encode.py --mesh M.obj --cache A.pc2 -o OUT.pdeanim [--ranges 4]
      [--max-error 1e-3] [--max-segment 120] [--scheduler tcp://host:8786 | --workers 2]
      [--pdeanim build/bin/pdeanim] [--work-dir DIR] [--json REPORT.json]

Exit code: 0 when the joined file is written, 1 when a step fails (its stderr is shown).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def run(cmd):
    """Runs one pdeanim command; returns its stdout, raises with its stderr on failure."""
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd[:2]), p.returncode, p.stderr.strip()))
    return p.stdout


def split(segments, ranges):
    """Consecutive runs of whole segments, as even in segment count as they can be."""
    n = len(segments)
    ranges = max(1, min(ranges, n))
    out, start = [], 0
    for k in range(ranges):
        end = start + (n - start) // (ranges - k)
        out.append((segments[start]["frame_begin"], segments[end - 1]["frame_end"]))
        start = end
    return out


def encode_range(pdeanim, source, plan, frames, out):
    run([pdeanim, "encode", "--plan", plan] + source + ["--frames", "%d:%d" % frames, "-o", out, "--quiet"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", required=True)
    ap.add_argument("--cache", help="PC2 point cache")
    ap.add_argument("--mdd", help="MDD point cache")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--max-error", default="1e-3")
    ap.add_argument("--max-segment", default="120")
    ap.add_argument("--fps", help="frame rate of the PC2 (as pdeanim encode --fps)")
    ap.add_argument("--ranges", type=int, default=4, help="tasks (ranges of whole segments)")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    ap.add_argument("--pdeanim", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "bin", "pdeanim"))
    ap.add_argument("--work-dir", help="where the plan and partial files go (default: a temporary directory)")
    ap.add_argument("--json", help="write a report (ranges, files, join summary) to this file")
    a = ap.parse_args()
    if (a.cache is None) == (a.mdd is None):
        ap.error("give one of --cache and --mdd")
    from dask.distributed import Client, LocalCluster

    source = ["--mesh", a.mesh] + (["--cache", a.cache] if a.cache else ["--mdd", a.mdd])
    if a.fps:
        source += ["--fps", a.fps]
    work = a.work_dir or tempfile.mkdtemp(prefix="pdeanim_dask_")
    os.makedirs(work, exist_ok=True)
    plan = os.path.join(work, "plan.pdeanim")
    try:
        run([a.pdeanim, "plan"] + source + ["--max-error", a.max_error, "--max-segment", a.max_segment, "-o", plan, "--quiet"])
        segments = json.loads(run([a.pdeanim, "info", plan, "--json"]))["segments"]
        ranges = split(segments, a.ranges)
        cluster = None if a.scheduler else LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                                                        dashboard_address=None)
        with Client(a.scheduler or cluster) as client:
            futures = [client.submit(encode_range, a.pdeanim, source, plan, r,
                                     os.path.join(work, "part_%d_%d.pdeanim" % r), pure=False) for r in ranges]
            parts = client.gather(futures)
        if cluster is not None:
            cluster.close()
        report = json.loads(run([a.pdeanim, "join"] + parts + ["-o", a.output, "--json", "-"]))
    except (RuntimeError, OSError) as e:
        print("dask_encode: %s" % e, file=sys.stderr)
        return 1
    report["ranges"] = [list(r) for r in ranges]
    report["work_dir"] = work
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=2)
    print("%s: %d bytes from %d ranges %s, max error %.4g (bound %.4g)" % (
        a.output, report["bytes"], len(ranges), ", ".join("%d:%d" % r for r in ranges), report["max_error_abs"],
        report["bound_abs"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
