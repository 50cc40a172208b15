#!/usr/bin/env python3
"""Rounds of strokes, as the paper's user works (3.1.2: strokes are added until the mask is
right): a capture's synthetic strokes are round 0; each round looks at the run's masks
against the true ones and adds up to N lines per view where they are most wrong
(`hairgraph-synth --correct`), reruns the default graph through the same cache and scores
the masks. The last round's run is scored in full (strands, guides out).

    python3 bench/rounds.py --work /tmp/q --styles curly long    # captures as quality.py makes them
    python3 bench/rounds.py --work /tmp/q --rounds 2 --per-view 2

Reads WORK/STYLE/capture-full (with truth/), WORK/STYLE/out-default (round 0's run, from
bench/quality.py) and WORK/STYLE/cache; writes WORK/STYLE/round-R/ (capture-full, capture,
out, eval.json) and prints a table of mask IoU per round.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REAL = ("harolongo", "sintel")


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, logfile):
    with open(logfile, "w") as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError("%s failed (%d), see %s" % (os.path.basename(cmd[0]), r.returncode, logfile))


def maskScores(ev):
    return {v["view"]: v["mask_iou"] for v in ev.get("views", []) if v.get("mask_iou") is not None}


def evaluate(args, truth, result, js, style, masks_only):
    if masks_only:  # a result folder holding only the masks: the views' figures alone
        only = js + ".masks"
        shutil.rmtree(only, ignore_errors=True)
        os.makedirs(os.path.join(only, "stages"))
        os.symlink(os.path.abspath(os.path.join(result, "stages", "masks")),
                   os.path.join(only, "stages", "masks"))
        result = only
    cmd = [os.path.join(args.bin, "hairgraph-eval"), "--truth", truth, "--result", result,
           "--json", js] + (["--truth-frame"] if style in REAL else [])
    run(cmd, js + ".log")
    with open(js) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", required=True, help="bench/quality.py's --work folder")
    ap.add_argument("--styles", nargs="+", default=["short", "bob", "long", "wavy", "curly", "harolongo", "sintel"])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--per-view", type=int, default=2, help="lines added per view and round, at most")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--md", help="also write the table to this file")
    args = ap.parse_args()

    rows = []
    for style in args.styles:
        d = os.path.join(args.work, style)
        prev_cap, prev_out = os.path.join(d, "capture-full"), os.path.join(d, "out-default")
        truth = os.path.join(prev_cap, "truth")
        ev0 = os.path.join(prev_out + ".eval.json")
        if not os.path.exists(ev0):
            log("%s: no %s (run bench/quality.py first)" % (style, ev0))
            continue
        with open(ev0) as f:
            per_round = [maskScores(json.load(f))]
        final = None
        for r in range(1, args.rounds + 1):
            rd = os.path.join(d, "round-%d" % r)
            cap, blind, out = os.path.join(rd, "capture-full"), os.path.join(rd, "capture"), os.path.join(rd, "out")
            shutil.rmtree(rd, ignore_errors=True)
            os.makedirs(rd)
            log("%s: round %d strokes" % (style, r))
            run([os.path.join(args.bin, "hairgraph-synth"), "--correct", prev_cap, "--masks",
                 os.path.join(prev_out, "stages", "masks"), "--out", cap,
                 "--strokes-per-view", str(args.per_view)], os.path.join(rd, "correct.log"))
            os.makedirs(blind)
            for name in os.listdir(cap):  # what the run sees: no truth/
                if os.path.isfile(os.path.join(cap, name)):
                    shutil.copy2(os.path.join(cap, name), blind)
            log("%s: round %d run" % (style, r))
            run([os.path.join(args.bin, "hairgraph"), "run", os.path.join(ROOT, "graphs", "default.yaml"),
                 "--capture", blind, "--out", out, "--cache", os.path.join(d, "cache"), "--plain"],
                os.path.join(rd, "run.log"))
            last = r == args.rounds
            log("%s: round %d eval" % (style, r))
            ev = evaluate(args, truth, out, os.path.join(rd, "eval.json"), style, not last)
            per_round.append(maskScores(ev))
            if last:
                final = ev
            prev_cap, prev_out = cap, out
        rows.append((style, per_round, final))
        log(table(rows[-1:], args))

    md = table(rows, args)
    print(md)
    if args.md:
        with open(args.md, "w") as f:
            f.write(md + "\n")


def f1At(ev, dist_cm):
    for s in (ev or {}).get("strands", {}).get("scores", []):
        if abs(s["dist_cm"] - dist_cm) < 1e-6:
            return s["f1"]
    return None


def table(rows, args):
    head = ["style"] + ["mask IoU round %d (min view)" % r for r in range(args.rounds + 1)] + \
           ["views >= 0.95 last round", "F1 @5 mm last round", "guides > 2 cm out last round"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for style, per_round, final in rows:
        c = [style]
        for m in per_round:
            v = list(m.values())
            c.append("%.3f (%.3f)" % (sum(v) / len(v), min(v)) if v else "-")
        last = list(per_round[-1].values())
        c.append("%d of %d" % (sum(x >= 0.95 for x in last), len(last)))
        f1 = f1At(final, 0.5)
        c.append("-" if f1 is None else "%.3f" % f1)
        c.append(str((final or {}).get("strands", {}).get("guides_beyond_limit", "-")))
        out.append("| " + " | ".join(c) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    main()
