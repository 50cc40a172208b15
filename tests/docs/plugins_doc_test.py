#!/usr/bin/env python3
"""docs/plugins.md stays true: the files it quotes are the example's files, byte for byte; the
example builds in the tree and, as a plugin author's own project, outside it against the build
folder (find_package(hairgraph)); and its graph runs through the real CLI with either plugin.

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

cli = os.path.join(build, "bin/hairgraph")


def run_graph(plugin_dir, tmp, label):
    """The example graph with the plugin in plugin_dir: every view blurred, then all cached."""
    env = dict(os.environ, HAIRGRAPH_PLUGIN_PATH=plugin_dir)
    nodes = subprocess.run([cli, "nodes", "blur"], env=env, capture_output=True, text=True)
    if nodes.returncode != 0 or "sigma" not in nodes.stdout:
        failures.append("%s: hairgraph nodes blur: rc %d\n%s%s" % (
            label, nodes.returncode, nodes.stdout, nodes.stderr))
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
            failures.append("%s: %s run: rc %d\n%s" % (label, attempt, run.returncode, run.stderr))
            return
        status = [n["status"] for n in json.load(open(report))["nodes"]]
        want = "ran" if attempt == "first" else "cached"
        if status != [want] * len(views):
            failures.append("%s: %s run: statuses %s, expected %d x %s" % (
                label, attempt, status, len(views), want))
    for v in views:
        if not os.path.exists(os.path.join(tmp, "out/blurred/%s.png" % v)):
            failures.append("%s: the example graph wrote no blurred/%s.png" % (label, v))


def cache_value(name):
    for line in open(os.path.join(build, "CMakeCache.txt")):
        if line.startswith(name + ":"):
            return line.split("=", 1)[1].strip()
    return ""


with tempfile.TemporaryDirectory() as tmp:
    # Built in the tree, into build/docs/plugins.
    run_graph(os.path.join(build, "docs/plugins"), os.path.join(tmp, "in"), "in the tree")

    # Built outside it, against the build folder as a CMake package, as docs/plugins.md says.
    oot = os.path.join(tmp, "oot")
    configure = [cache_value("CMAKE_COMMAND") or "cmake",
        "-S", os.path.join(source, "docs/examples/outoftree"), "-B", oot,
        "-DCMAKE_BUILD_TYPE=Release", "-Dhairgraph_DIR=" + os.path.abspath(build)]
    generator = cache_value("CMAKE_GENERATOR")
    if generator:
        configure += ["-G", generator]
    launcher = cache_value("CMAKE_CXX_COMPILER_LAUNCHER")
    if launcher:
        configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=" + launcher)
    steps = [configure, [configure[0], "--build", oot]]
    for step in steps:
        r = subprocess.run(step, capture_output=True, text=True)
        if r.returncode != 0:
            failures.append("out of the tree: %s: rc %d\n%s%s" % (
                " ".join(step), r.returncode, r.stdout[-3000:], r.stderr[-3000:]))
            break
    else:
        if "warning:" in r.stdout + r.stderr:
            failures.append("out of the tree: the build has warnings\n" + r.stdout[-3000:])
        t = subprocess.run([os.path.join(oot, "blur/blur_test")], capture_output=True, text=True)
        if t.returncode != 0:
            failures.append("out of the tree: blur_test failed\n" + t.stdout[-3000:])
        run_graph(os.path.join(oot, "plugins"), os.path.join(tmp, "oot-run"), "out of the tree")

for f in failures:
    print("FAIL:", f)
print("plugins doc: %d quoted files, %d failures" % (len(quoted), len(failures)))
sys.exit(1 if failures else 0)
