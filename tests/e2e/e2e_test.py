#!/usr/bin/env python3
"""End-to-end test of graphs/default.yaml on the bundled synthetic capture (samples/bob).

Asserts properties of the real output against the capture's truth:
  1. a cold run succeeds and writes a valid HairWorks .apx (counts consistent with the
     growth mesh: numVertices = numGuideHairs x 8, endIndices = (i+1) 8 - 1);
  2. hairgraph-eval (when built) scores the guides above a fixed F1 floor, and the exported
     guides have 8 vertices each, roots on their growth-mesh vertices, no U-shapes, and
     stay within 2 cm of the true hair volume;
  3. a second run reports every instance cached;
  4. changing one view's strokes reruns that view's segment and what its new mask feeds,
     and nothing of the other seven views;
  5. `hairgraph run --eval`, with the truth back in the capture, runs nothing new and gives
     the figures hairgraph-eval gives (OUT/eval.json).

  e2e_test.py BUILD_DIR SOURCE_DIR
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

build, source = sys.argv[1], sys.argv[2]
hairgraph = os.path.join(build, "bin", "hairgraph")
evaluator = os.path.join(build, "bin", "hairgraph-eval")
# Floors well under the measured figures (README quality table: about 0.7 at 5 mm / 30 deg,
# 0.85-0.92 at 10 mm / 45 deg on samples/bob), far above the combed-down baseline.
F1_FLOORS = {0.5: 0.50, 1.0: 0.70}

failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(capture, out, cache, report, extra=()):
    cmd = [hairgraph, "run", os.path.join(source, "graphs", "default.yaml"), "--capture", capture,
           "--out", out, "--cache", cache, "--report", report, "--jobs", "2", *extra]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if p.returncode != 0:
        print(p.stdout[-4000:])
        raise SystemExit(f"FAIL hairgraph run exited {p.returncode}")
    with open(report) as f:
        return json.load(f)


work = tempfile.mkdtemp(prefix="hairgraph-e2e-")
try:
    capture = os.path.join(work, "capture")
    shutil.copytree(os.path.join(source, "samples", "bob"), capture)
    truth = os.path.join(capture, "truth")
    shutil.move(truth, os.path.join(work, "truth"))  # the pipeline must not see the truth
    truth = os.path.join(work, "truth")
    out, cache, report = (os.path.join(work, n) for n in ("out", "cache", "report.json"))

    # 1. cold run
    rep = run(capture, out, cache, report)
    check(all(n["status"] == "ran" for n in rep["nodes"]), "cold run: every instance ran")
    for name in ("hair.apx", "growth_mesh.fbx", "hair.tfx", "hair.usda", "strands.ply"):
        check(os.path.getsize(os.path.join(out, name)) > 0, f"{name} written")
    apx = open(os.path.join(out, "hair.apx")).read()

    def value(name):
        m = re.search(r'<value name="%s" type="U32">(\d+)</value>' % name, apx)
        return int(m.group(1)) if m else -1

    guides, verts = value("numGuideHairs"), value("numVertices")
    check(guides > 100, f"apx: {guides} guides (> 100)")
    check(verts == guides * 8, f"apx: numVertices {verts} = numGuideHairs x 8")
    m = re.search(r'<array name="endIndices" size="(\d+)" type="U32">([^<]*)</array>', apx)
    ends = [int(x) for x in re.split(r"[,\s]+", m.group(2).strip())] if m else []
    check(ends == [(i + 1) * 8 - 1 for i in range(guides)], "apx: endIndices = (i+1) 8 - 1")

    # 2. quality against the truth
    if os.path.exists(evaluator):
        ej = os.path.join(work, "eval.json")
        p = subprocess.run([evaluator, "--truth", truth, "--result", out, "--json", ej],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        print(p.stdout)
        check(p.returncode == 0, "hairgraph-eval ran")
        if p.returncode == 0:
            text = open(ej).read()
            ev = json.loads(text)
            scores = {round(r["dist_cm"], 3): r["f1"] for r in ev.get("strands", {}).get("scores", [])}
            for dist, floor in F1_FLOORS.items():
                f1 = scores.get(dist)
                check(f1 is not None and f1 >= floor, f"F1 at {dist * 10:g} mm = {f1} >= {floor}")
            # Issue 6's shape guarantees on what export wrote (stages/strands.hgs).
            st = ev.get("strands", {})
            check(st.get("vertices_min") == 8 and st.get("vertices_max") == 8,
                  f"every guide has exactly 8 vertices ({st.get('vertices_min')}..{st.get('vertices_max')})")
            off = st.get("root_offset_max_cm")
            check(off is not None and off < 1e-3, f"every root on its growth-mesh vertex (max offset {off} cm)")
            check(st.get("u_shapes") == 0, f"no U-shaped guide after trim (u_shaped {st.get('u_shaped')})")
            # The goal: no guide more than 2 cm out of the true hair volume (farthest
            # measured on this capture 1.4 cm; before segment's boundary refinement one guide at
            # the back of the crown ran 2.1 cm out).
            ex = st.get("excursion_cm", {}).get("max")
            check(st.get("guides_beyond_limit", 99) == 0,
                  f"no guide leaves the true hair volume by > 2 cm "
                  f"({st.get('beyond_limit')}, farthest {ex} cm)")
    else:
        print("note: hairgraph-eval not built; quality not checked")

    # 3. no-op rerun
    rep = run(capture, out, cache, report)
    check(all(n["status"] == "cached" for n in rep["nodes"]), "second run: every instance cached")

    # 4. one view re-segmented: a hair stroke added on view 045
    strokes = os.path.join(capture, "045.strokes.png")
    subprocess.run(["oiiotool", strokes, "--fill:color=0,0,1", "12x12+230+120", "-o",
                    strokes + ".tmp.png"], check=True)
    os.replace(strokes + ".tmp.png", strokes)
    rep = run(capture, out, cache, report)
    ran = {n["id"] for n in rep["nodes"] if n["status"] == "ran"}
    print("reran:", sorted(ran))
    check("segment[045]" in ran, "segment[045] reran")
    # The overlays draw the (new) strands over every view's photo, so all eight rerun; no
    # other per-view node of another view may.
    others = [v for v in ("000", "090", "135", "180", "225", "270", "315")]
    check(not any(f"[{v}]" in i for i in ran for v in others if not i.startswith("overlay[")),
          "no segment/orient2d/landmarks instance of another view reran")
    allowed = {"segment[045]", "orient2d[045]", "landmarks[045]", "pose", "hull", "orient3d",
               "diffuse", "trace", "trim", "export"}
    check(all(i in allowed or i.startswith("overlay[") for i in ran),
          "only 045's chain, the gathering nodes and the overlays reran")
    # The .fbx (growth mesh + head) takes no strands: it stays cached.
    check("fbx" not in ran and any(n["id"] == "fbx" for n in rep["nodes"]),
          "the fbx node stayed cached")
    # The head's depth buffers take the posed head and the photos' sizes, no mask: cached,
    # so trace does not rasterise the head into the eight views again.
    check("headdepth" not in ran and any(n["id"] == "headdepth" for n in rep["nodes"]),
          "headdepth stayed cached")
    # The automatic first guess takes the photo only: 045's stays cached too.
    check("guess[045]" not in ran and any(n["id"] == "guess[045]" for n in rep["nodes"]),
          "guess[045] stayed cached")

    # 5. --eval on the capture with its truth: nothing reruns (truth/ is not an input), and
    # OUT/eval.json holds the same figures as hairgraph-eval on the same products.
    shutil.move(truth, os.path.join(capture, "truth"))
    rep = run(capture, out, cache, report, ["--eval"])
    check(all(n["status"] == "cached" for n in rep["nodes"]), "--eval run: every instance cached")
    ej = os.path.join(out, "eval.json")
    check(os.path.exists(ej), "--eval wrote OUT/eval.json")
    if os.path.exists(ej) and os.path.exists(evaluator):
        ej2 = os.path.join(work, "eval2.json")
        subprocess.run([evaluator, "--truth", os.path.join(capture, "truth"), "--result", out,
                        "--json", ej2], check=True, stdout=subprocess.DEVNULL)
        a = json.load(open(ej))["strands"]["scores"]
        b = json.load(open(ej2))["strands"]["scores"]
        check(a == b, "--eval figures equal hairgraph-eval's")
finally:
    shutil.rmtree(work, ignore_errors=True)

print(f"{len(failures)} failed" if failures else "e2e: all checks passed")
sys.exit(1 if failures else 0)
