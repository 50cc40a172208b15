#!/usr/bin/env python3
"""docs/plugins.md stays true: the files it quotes are the example's files, byte for byte, and
the example's graph runs through the real CLI with the example's plugin.

usage: plugins_doc_test.py BUILD_DIR SOURCE_DIR
"""
import json
import os
import re
import subprocess
import sys
import tempfile

build, source = sys.argv[1], sys.argv[2]
failures = []

# A quoted file is a line "`docs/examples/...`:" followed by a fenced block.
doc = open(os.path.join(source, "docs/plugins.md")).read()
quoted = re.findall(r"^`(docs/examples/[^`]+)`:\n```[a-z]*\n(.*?)^```$", doc, re.M | re.S)
if len(quoted) < 4:
    failures.append("docs/plugins.md quotes %d example files, expected at least 4" % len(quoted))
for path, text in quoted:
    full = os.path.join(source, path)
    if not os.path.exists(full):
        failures.append("docs/plugins.md quotes %s, which does not exist" % path)
    elif open(full).read() != text:
        failures.append("docs/plugins.md's copy of %s differs from the file" % path)

env = dict(os.environ, HAIRGRAPH_PLUGIN_PATH=os.path.join(build, "docs/plugins"))
cli = os.path.join(build, "bin/hairgraph")
nodes = subprocess.run([cli, "nodes", "blur"], env=env, capture_output=True, text=True)
if nodes.returncode != 0 or "sigma" not in nodes.stdout:
    failures.append("hairgraph nodes blur: rc %d\n%s%s" % (nodes.returncode, nodes.stdout,
                                                         nodes.stderr))

with tempfile.TemporaryDirectory() as tmp:
    graph = os.path.join(source, "docs/examples/blur/graph.yaml")
    capture = os.path.join(source, "samples/bob")
    views = sorted(f[:3] for f in os.listdir(capture) if re.fullmatch(r"\d{3}\.jpg", f))
    for attempt in ("first", "second"):
        report = os.path.join(tmp, attempt + ".json")
        run = subprocess.run([cli, "run", graph, "--capture", capture, "--out",
                              os.path.join(tmp, "out"), "--cache", os.path.join(tmp, "cache"),
                              "--set", "blur.sigma=5", "--report", report],
                             env=env, capture_output=True, text=True)
        if run.returncode != 0:
            failures.append("%s run: rc %d\n%s" % (attempt, run.returncode, run.stderr))
            break
        status = [n["status"] for n in json.load(open(report))["nodes"]]
        want = "ran" if attempt == "first" else "cached"
        if status != [want] * len(views):
            failures.append("%s run: statuses %s, expected %d x %s" % (attempt, status,
                                                                      len(views), want))
    for v in views:
        if not os.path.exists(os.path.join(tmp, "out/blurred/%s.png" % v)):
            failures.append("the example graph wrote no blurred/%s.png" % v)

for f in failures:
    print("FAIL:", f)
print("plugins doc: %d quoted files, %d failures" % (len(quoted), len(failures)))
sys.exit(1 if failures else 0)
