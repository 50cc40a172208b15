#!/usr/bin/env python3
"""Quality table of issue 7: our pipeline against the naive baseline on synthetic captures.

For each style (procedural short, bob, long, wavy, curly; real harolongo and sintel when their
files exist) this makes a capture with hairgraph-synth (seed 1, 540 x 720, strokes), copies it
without truth/ (the run must not see the truth), runs graphs/default.yaml and
graphs/baseline.yaml on the copy (one shared cache: the baseline only reruns comb + export),
scores both with hairgraph-eval against the truth and prints a markdown table; the table is
also written to bench/quality.md with the date, the machine and the command.

    python3 bench/quality.py                       # every style, binaries in build/bin
    python3 bench/quality.py --styles short bob    # some styles
    python3 bench/quality.py --work /tmp/q --reuse # keep captures/runs in /tmp/q, reuse them

Styles run one after another (the machine is shared); each takes a few minutes (the render
is about half of it). Python 3 standard library only.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ASSETS = os.path.join(os.path.dirname(ROOT), "shared", "assets", "hair")
PROCEDURAL = ["short", "bob", "long", "wavy", "curly"]
REAL = {
    "harolongo": ("harolongo/harolongo.data", "harolongo/female_head.obj"),
    "sintel": ("sintel/sintel_hair.tfx", "sintel/sintel.obj"),
}
# (dist_cm, angle_deg) thresholds of the table: 2 mm / 20 deg, 5 mm / 30 deg, 10 mm / 45 deg.
THRESHOLDS = [(0.2, 20.0), (0.5, 30.0), (1.0, 45.0)]
# Vertices per guide of the ceiling guides (the export's default, `export.vertices`).
CEILING_VERTICES = 8


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, logfile, env=None):
    t = time.time()
    with open(logfile, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=env)
    if r.returncode != 0:
        raise RuntimeError("%s failed (%d), see %s" % (os.path.basename(cmd[0]), r.returncode, logfile))
    return time.time() - t


def makeCapture(args, style, cap):
    if args.reuse and os.path.isdir(os.path.join(cap, "truth")):
        return 0.0
    tmp = cap + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    cmd = [os.path.join(args.bin, "hairgraph-synth"), "--seed", "1", "--out", tmp]
    if style in REAL:
        hair, head = REAL[style]
        cmd += ["--hair", os.path.join(args.assets, hair), "--head", os.path.join(args.assets, head)]
    else:
        cmd += ["--style", style]
    dt = run(cmd, cap + ".synth.log")
    shutil.rmtree(cap, ignore_errors=True)
    os.rename(tmp, cap)
    return dt


def copyWithoutTruth(cap, dst):
    shutil.rmtree(dst, ignore_errors=True)
    os.makedirs(dst)
    for name in os.listdir(cap):
        src = os.path.join(cap, name)
        if name != "truth" and os.path.isfile(src):
            shutil.copy2(src, dst)


def runGraph(args, graph, capture, out, cache, env, sets=()):
    report = out + ".report.json"
    if args.reuse and os.path.exists(report) and os.path.exists(os.path.join(out, "stages", "strands.hgs")):
        return 0.0
    cmd = [os.path.join(args.bin, "hairgraph"), "run", os.path.join(ROOT, "graphs", graph),
           "--capture", capture, "--out", out, "--cache", cache, "--report", report, "--plain"]
    for s in sets:
        cmd += ["--set", s]
    return run(cmd, out + ".log", env)


def truthCell(r):
    """How many true strands were scored: of the file, or (real models) of the rendered ones."""
    st = r["ours"].get("strands", {})
    if st.get("truth_from") == "rendered.data":
        return "%d rendered" % st.get("truth_strands", 0)
    return "%d of %d" % r["truth"]


def decimatedTruth(truth, dst, keep):
    """truth/ with every k-th true strand (at most `keep`), the rest linked: the scores are
    fractions over strands, so a uniform subsample estimates them at a fraction of the cost
    (the bundled sample keeps 2000 of 40000 the same way)."""
    with open(os.path.join(truth, "strands.data"), "rb") as f:
        data = f.read()
    n = struct.unpack_from("<i", data, 0)[0]
    if keep <= 0 or n <= keep:
        return truth, n, n
    k = -(-n // keep)
    shutil.rmtree(dst, ignore_errors=True)
    os.makedirs(dst)
    for name in os.listdir(truth):
        if name != "strands.data":
            os.symlink(os.path.join(os.path.abspath(truth), name), os.path.join(dst, name))
    parts, off, kept = [], 4, 0
    for i in range(n):
        m = struct.unpack_from("<i", data, off)[0]
        end = off + 4 + 12 * m
        if i % k == 0:
            parts.append(data[off:end])
            kept += 1
        off = end
    with open(os.path.join(dst, "strands.data"), "wb") as f:
        f.write(struct.pack("<i", kept))
        f.write(b"".join(parts))
    return dst, kept, n


def hasCeiling(js):
    try:
        with open(js) as f:
            return "ceiling" in json.load(f).get("strands", {})
    except (OSError, ValueError):
        return False


def startEval(args, truth, out, real=False, ceiling=False):
    js = out + ".eval.json"
    if args.reuse and os.path.exists(js) and (not ceiling or hasCeiling(js)):
        return None
    log_ = open(out + ".eval.log", "w")
    # Real models grow on their own head, whose frame is not the template's: their strands
    # are compared in the truth's frame, through the estimated and the true pose.
    frame = ["--truth-frame"] if real else []
    # The ceiling (best 200 guides of 8 vertices from the truth) depends on the run only
    # through its growth mesh (and, in the truth frame, its pose): scored with ours alone.
    extra = ["--ceiling", str(CEILING_VERTICES)] if ceiling else []
    return subprocess.Popen([os.path.join(args.bin, "hairgraph-eval"), "--truth", truth,
                             "--result", out, "--json", js] + frame + extra,
                            stdout=log_, stderr=subprocess.STDOUT)


def finishEval(proc, out):
    if proc is not None and proc.wait() != 0:
        raise RuntimeError("hairgraph-eval failed, see %s.eval.log" % out)
    with open(out + ".eval.json") as f:
        return json.load(f)


def score(ev, dist, angle, ceiling=False):
    st = ev.get("strands", {})
    for s in (st.get("ceiling", {}) if ceiling else st).get("scores", []):
        if abs(s["dist_cm"] - dist) < 1e-6 and abs(s["angle_deg"] - angle) < 1e-6:
            return s
    return None


def median(xs):
    xs = sorted(x for x in xs if x is not None)
    if not xs:
        return None
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def stageFigures(ev):
    """Mask IoU mean, pose rotation, hull IoU, orient2d / orient3d median errors (deg)."""
    views = ev.get("views", [])
    ious = [v["mask_iou"] for v in views if "mask_iou" in v]
    o2 = median([v["orient2d"].get("median_deg") for v in views if "orient2d" in v])
    hull = ev.get("hull", {})
    o3 = ev.get("orient3d", {})
    return {
        "mask_iou": sum(ious) / len(ious) if ious else None,
        # Real models: against the template fitted to their own head (`pose_fit`), since
        # their true pose is of another head's frame.
        "pose_deg": ev.get("pose_fit", ev.get("pose", {})).get("rotation_deg"),
        "hull_iou": hull.get("volume", {}).get("iou"),
        "orient2d_deg": o2,
        "orient3d_deg": o3.get("orientation_outer", {}).get("median_deg"),
    }


def fmt(x, nd=2):
    return "-" if x is None else ("%.*f" % (nd, x))


def table(rows):
    head = ["style"]
    for d, a in THRESHOLDS:
        head += ["F1 %g mm/%g° ours" % (d * 10, a), "base"]
    head += ["margin @5 mm", "ceiling F1 @5 mm", "P / R @10 mm ours", "P / R @10 mm base", "guides > 2 cm out / U-shapes ours", "mask IoU", "pose rot °",
             "hull IoU", "orient2d med °", "orient3d med °", "time ours s", "true strands scored"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        c = [r["style"]]
        for t in THRESHOLDS:
            so, sb = score(r["ours"], *t), score(r["base"], *t)
            c += [fmt(so and so["f1"]), fmt(sb and sb["f1"])]
        so, sb = score(r["ours"], *THRESHOLDS[1]), score(r["base"], *THRESHOLDS[1])
        c.append(fmt(so["f1"] - sb["f1"]) if so and sb else "-")
        sc = score(r["ours"], *THRESHOLDS[1], ceiling=True)
        c.append(fmt(sc and sc["f1"]))
        for ev in (r["ours"], r["base"]):
            s = score(ev, *THRESHOLDS[2])
            c.append("%s / %s" % (fmt(s and s["precision"]), fmt(s and s["recall"])))
        st = r["ours"].get("strands", {})
        cl = st.get("ceiling", {}).get("guides_beyond_limit")
        c.append("%s / %s%s" % (st.get("guides_beyond_limit", "-"), st.get("u_shapes", "-"),
                                "" if cl is None else " (ceiling %d)" % cl))
        f = stageFigures(r["ours"])
        c += [fmt(f["mask_iou"], 3), fmt(f["pose_deg"]), fmt(f["hull_iou"], 3),
              fmt(f["orient2d_deg"], 1), fmt(f["orient3d_deg"], 1), fmt(r["time_ours"], 0),
              truthCell(r)]
        out.append("| " + " | ".join(c) + " |")
    return "\n".join(out)


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return "%s, %d cores, %s %s" % (cpu, os.cpu_count() or 0, platform.system(), platform.release())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--styles", nargs="+", default=PROCEDURAL + list(REAL))
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--assets", default=ASSETS, help="folder of the real hair models")
    ap.add_argument("--work", default="/tmp/hairgraph-quality", help="captures, runs, caches")
    ap.add_argument("--reuse", action="store_true", help="reuse captures/runs/evals in --work")
    ap.add_argument("--truth-strands", type=int, default=0,
                    help="score against every k-th true strand, at most this many (0: all)")
    ap.add_argument("--notes", help="markdown file appended to the table (how it was run, findings)")
    ap.add_argument("--md", default=os.path.join(ROOT, "bench", "quality.md"))
    ap.add_argument("--set", action="append", default=[], metavar="NODE.PARAM=VALUE",
                    help="parameter for the default graph's run (output in out-default-set/; with --reuse, remove it when changing --set)")
    args = ap.parse_args()

    env = dict(os.environ)
    env.setdefault("HAIRGRAPH_ASSETS", os.path.join(ROOT, "assets"))
    rows, missing = [], []
    for style in args.styles:
        if style in REAL and not all(os.path.exists(os.path.join(args.assets, p)) for p in REAL[style]):
            missing.append("%s (model files not found)" % style)
            continue
        if style not in REAL and style not in PROCEDURAL:
            missing.append("%s (unknown style)" % style)
            continue
        d = os.path.join(args.work, style)
        os.makedirs(d, exist_ok=True)
        cap = os.path.join(d, "capture-full")
        try:
            log("%s: capture" % style)
            makeCapture(args, style, cap)
            blind = os.path.join(d, "capture")  # what the runs see: no truth/
            copyWithoutTruth(cap, blind)
            cache = os.path.join(d, "cache")
            log("%s: default graph" % style)
            ours = os.path.join(d, "out-default-set" if args.set else "out-default")
            runGraph(args, "default.yaml", blind, ours, cache, env, args.set)
            with open(ours + ".report.json") as f:
                t_ours = json.load(f).get("total_seconds")
            log("%s: baseline graph" % style)
            runGraph(args, "baseline.yaml", blind, os.path.join(d, "out-baseline"), cache, env)
            log("%s: eval" % style)
            truth, kept, total = decimatedTruth(os.path.join(cap, "truth"),
                                                os.path.join(d, "truth-eval"), args.truth_strands)
            # the two scorings run side by side (each is mostly single-threaded)
            po = startEval(args, truth, ours, style in REAL, ceiling=True)
            pb = startEval(args, truth, os.path.join(d, "out-baseline"), style in REAL)
            ours = finishEval(po, ours)
            base = finishEval(pb, os.path.join(d, "out-baseline"))
        except Exception as e:  # a failed style is reported, the others still run
            log("%s: FAILED: %s" % (style, e))
            missing.append("%s (%s)" % (style, e))
            continue
        rows.append({"style": style, "ours": ours, "base": base, "time_ours": t_ours or None,
                     "truth": (kept, total)})
        log(table(rows[-1:]))

    md = table(rows)
    print(md)
    cmd = "python3 bench/quality.py " + " ".join(sys.argv[1:])
    text = ["# Quality table (issue 7)", "",
            "Our pipeline (`graphs/default.yaml`) against the naive baseline (`graphs/baseline.yaml`:",
            "straight strands combed down from the growth-mesh roots until they leave the hull) on",
            "synthetic captures (hairgraph-synth, seed 1, 540 x 720, strokes; the runs see the",
            "capture without `truth/`), scored by hairgraph-eval. F1 of the interpolated strands",
            "against the truth at distance / angle thresholds; margin = ours - baseline at 5 mm / 30°;",
            "mask IoU = mean over the views; orient2d = median over views of the per-view median",
            "error; orient3d = median error on the hull's outer voxels; pose rot = rotation error of the",
            "estimated pose (real models: against the template fitted to their head); time = cold run of the default graph (wall clock on a busy machine). Strands",
            "are scored against a uniform subsample of the true strands (every k-th, `--truth-strands`).",
            "Ceiling = the truth in the guide format: for each growth-mesh vertex the true strand",
            "rooted nearest, pinned on it and resampled to %d vertices, scored the same way" % CEILING_VERTICES,
            "(`hairgraph-eval --ceiling`; real models: in the truth frame, vertices placed by our pose).",
            "", md, ""]
    if missing:
        text += ["Missing: " + "; ".join(missing), ""]
    text += ["- date: %s" % datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC"),
             "- machine: %s (shared with other jobs)" % machine(),
             "- command: `%s`" % cmd.strip(), ""]
    if args.notes:
        with open(args.notes) as f:
            text += ["", f.read().rstrip(), ""]
    with open(args.md, "w") as f:
        f.write("\n".join(text))
    if missing:
        log("missing: " + "; ".join(missing))
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
