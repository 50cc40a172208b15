#!/usr/bin/env python3
"""End-to-end benchmark of the default graph against the paper's Table 2.

Runs, on one capture (default: samples/bob), with a fresh cache:
  1. a cold full run,
  2. a no-op rerun (everything cached),
  3. a rerun after changing one view's strokes (a few pixels of a stroke moved),
and prints per-node times next to the paper's figures, the three totals, and peak memory.

  python3 bench/bench.py [--capture samples/bob] [--jobs 2] [--repeat 3] [--json bench/result.json]

Wall times on a shared machine swing with the other jobs' load; every run also reports its
CPU seconds (user + sys, from /usr/bin/time), which move much less. With --repeat N the whole
sequence runs N times on fresh caches and the fastest of each figure is kept.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HAIRGRAPH = os.path.join(ROOT, "build", "bin", "hairgraph")

# The paper's Table 2 (seconds): 2D orientation per view (min-max over its six models),
# 3D orientation field, tracking.
PAPER = {
    "orient2d": "6.8-19.2 per view",
    "orient3d+diffuse": "5.2-25.5",
    "trace": "4.4-12.7",
}


def run(graph, capture, out, cache, jobs, report, extra=()):
    cmd = ["/usr/bin/time", "-v", HAIRGRAPH, "run", graph, "--capture", capture, "--out", out,
           "--cache", cache, "--jobs", str(jobs), "--report", report, *extra]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise SystemExit(f"bench: run failed ({p.returncode}): {' '.join(cmd)}")
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    peak_mb = int(m.group(1)) / 1024 if m else float("nan")
    cpu = sum(float(x) for x in re.findall(r"(?:User|System) time \(seconds\): ([0-9.]+)", p.stderr))
    with open(report) as f:
        rep = json.load(f)
    rep["cpu_seconds"] = cpu
    return wall, peak_mb, rep


def nudge_strokes(path):
    """A user's re-drawn stroke: a small blue dot added to the view's strokes, in place."""
    tmp = path + ".tmp.png"
    subprocess.run(["oiiotool", path, "--fill:color=0,0,1", "12x12+200+150", "-o", tmp], check=True)
    os.replace(tmp, path)


def main():
    global HAIRGRAPH
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--capture", default=os.path.join(ROOT, "samples", "bob"))
    ap.add_argument("--graph", default=os.path.join(ROOT, "graphs", "default.yaml"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--view", default="045", help="view whose strokes are changed")
    ap.add_argument("--hairgraph", default=os.path.join(ROOT, "build", "bin", "hairgraph"), help="the hairgraph program (another build to compare)")
    ap.add_argument("--repeat", type=int, default=1, help="run the sequence N times, keep the fastest")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()
    HAIRGRAPH = args.hairgraph

    best = None
    for _ in range(max(1, args.repeat)):
        r = once(args)
        if best is None:
            best = r
            best_one, best["one_chain"] = r["one"], dict(r["one_by_id"])
            continue
        for k in ("cold", "noop", "one", "cold_cpu", "noop_cpu", "one_cpu"):
            best[k] = min(best[k], r[k])
        best["peak"] = max(best["peak"], r["peak"])
        for i, secs in r["one_by_id"].items():
            best["one_by_id"][i] = min(best["one_by_id"].get(i, secs), secs)
        if r["one"] < best_one:  # the chain's timeline of the fastest one-view rerun
            best_one, best["one_start"], best["one_chain"] = r["one"], r["one_start"], r["one_by_id"]
        for t, secs in r["by_type"].items():
            best["by_type"][t] = [min(a, b) for a, b in zip(best["by_type"][t], secs)]
    report(best, args)


def once(args):
    work = tempfile.mkdtemp(prefix="hairgraph-bench-")
    try:
        capture = os.path.join(work, "capture")
        shutil.copytree(args.capture, capture, ignore=shutil.ignore_patterns("truth"))
        cache, out = os.path.join(work, "cache"), os.path.join(work, "out")
        rep = os.path.join(work, "report.json")

        cold, cold_mem, cold_rep = run(args.graph, capture, out, cache, args.jobs, rep)
        noop, noop_mem, noop_rep = run(args.graph, capture, out, cache, args.jobs, rep)
        strokes = os.path.join(capture, f"{args.view}.strokes.png")
        if not os.path.exists(strokes):
            raise SystemExit(f"bench: {strokes} does not exist")
        nudge_strokes(strokes)
        one, one_mem, one_rep = run(args.graph, capture, out, cache, args.jobs, rep)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    by_type = {}
    for n in cold_rep["nodes"]:
        by_type.setdefault(n["type"], []).append(n["seconds"])
    return {"cold": cold, "noop": noop, "one": one, "cold_cpu": cold_rep["cpu_seconds"],
            "noop_cpu": noop_rep["cpu_seconds"], "one_cpu": one_rep["cpu_seconds"],
            "cold_total": cold_rep["total_seconds"], "peak": max(cold_mem, noop_mem, one_mem),
            "by_type": by_type,
            "noop_cached": sum(n["status"] == "cached" for n in noop_rep["nodes"]),
            "noop_nodes": len(noop_rep["nodes"]),
            "one_ran": [n["id"] for n in one_rep["nodes"] if n["status"] == "ran"],
            "one_by_id": {n["id"]: n["seconds"] for n in one_rep["nodes"] if n["status"] == "ran"},
            "one_start": {n["id"]: n.get("start_seconds", 0.0) for n in one_rep["nodes"]
                          if n["status"] == "ran"}}


def report(r, args):
    print(f"{'node':<12} {'instances':>9} {'ours (s)':>18} {'paper (s)':>20}")
    for t, secs in r["by_type"].items():
        ours = f"{min(secs):.3f}-{max(secs):.3f}" if len(secs) > 1 else f"{secs[0]:.3f}"
        paper = PAPER.get(t, "")
        if t in ("orient3d", "diffuse"):
            paper = PAPER["orient3d+diffuse"] + " (both)"
        print(f"{t:<12} {len(secs):>9} {ours:>18} {paper:>20}")
    print()
    print(f"cold full run      {r['cold']:7.2f} s   CPU {r['cold_cpu']:6.2f} s   (report total {r['cold_total']:.2f} s, peak RSS {r['peak']:.0f} MB)")
    print(f"no-op rerun        {r['noop']:7.2f} s   CPU {r['noop_cpu']:6.2f} s   ({r['noop_cached']}/{r['noop_nodes']} cached)")
    print(f"one-view rerun     {r['one']:7.2f} s   CPU {r['one_cpu']:6.2f} s   ({100 * r['one'] / r['cold']:.0f} % of cold wall, "
          f"{100 * r['one_cpu'] / r['cold_cpu']:.0f} % of cold CPU; ran: {', '.join(r['one_ran'])})")
    # The one-view rerun is one chain: where its time goes, node by node (fastest of --repeat).
    print("one-view rerun, per node (s): " +
          ", ".join(f"{i} {secs:.2f}" for i, secs in r["one_by_id"].items() if not i.startswith("overlay")) +
          f"; overlays {sum(v for i, v in r['one_by_id'].items() if i.startswith('overlay')):.2f} in all")
    # Where the chain waits: each instance's start and end in the fastest one-view rerun
    # (seconds from the run's start; the report's start_seconds).
    print("one-view rerun, timeline of the fastest (start-end s): " +
          ", ".join(f"{i} {r['one_start'][i]:.2f}-{r['one_start'][i] + secs:.2f}"
                    for i, secs in r["one_chain"].items() if not i.startswith("overlay")))
    print(f"paper: about 30 s after the last segmentation, laptop with a GPU")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"cold_seconds": r["cold"], "noop_seconds": r["noop"], "one_view_seconds": r["one"],
                       "cold_cpu_seconds": r["cold_cpu"], "noop_cpu_seconds": r["noop_cpu"],
                       "one_view_cpu_seconds": r["one_cpu"], "peak_rss_mb": r["peak"],
                       "per_type": r["by_type"], "one_view_ran": r["one_ran"],
                       "one_view_per_node": r["one_by_id"],
                       "one_view_start": r["one_start"]}, f, indent=2)


if __name__ == "__main__":
    main()
