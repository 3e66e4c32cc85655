#!/usr/bin/python3
"""scripts/plot-experiment's path figure against the hand-made fixture
tests/data/paths/seed-3/paths.json, and its errors for missing or malformed
files. Usage: tests/plot_paths_test.py SOURCE_DIR WORK_DIR"""
import json
import os
import shutil
import subprocess
import sys

source, work = sys.argv[1], sys.argv[2]
script = os.path.join(source, "scripts", "plot-experiment")
fixture = os.path.join(source, "tests", "data", "paths", "seed-3", "paths.json")
failures = []


def check(what, ok):
    if not ok:
        failures.append(what)
        print(f"plot paths test: FAILED: {what}", file=sys.stderr)


def run(out, *args):
    r = subprocess.run([script, out, *args], capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr


shutil.rmtree(work, ignore_errors=True)
good = os.path.join(work, "good")
os.makedirs(os.path.join(good, "seed-3"))
shutil.copy(fixture, os.path.join(good, "seed-3"))
code, said = run(good, "--paths-only")
check(f"the fixture is drawn (exit {code}: {said})", code == 0)
check(f"every phase, goal, pose and collision is drawn ({said})",
      "2 phases x 3 goals, 106 poses, 3 collisions" in said)
png = os.path.join(good, "paths-seed-3.png")
check("paths-seed-3.png is written", os.path.exists(png))
if os.path.exists(png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    pixels = matplotlib.image.imread(png)
    height, width = pixels.shape[:2]
    check(f"two rows of three panels ({width} x {height})", width > height > 400)
    red = ((pixels[:, :, 0] > 0.9) & (pixels[:, :, 1] < 0.1) & (pixels[:, :, 2] < 0.1)).sum()
    check(f"collisions are marked in red ({red} red pixels)", red > 20)

code, said = run(good, "--paths-only", "--seed", "9")
check(f"a seed without paths is named ({code}: {said})", code == 1 and "no paths for seed 9" in said)

empty = os.path.join(work, "empty")
os.makedirs(empty)
code, said = run(empty, "--paths-only")
check(f"a directory without paths is an error ({code}: {said})", code == 1 and "no seed-N/paths.json" in said)

bad = os.path.join(work, "bad")
os.makedirs(os.path.join(bad, "seed-1"))
with open(fixture) as f:
    paths = json.load(f)
paths["phases"][1]["goals"]["hold_distance"]["poses"][2] = [1.0, 2.0]
with open(os.path.join(bad, "seed-1", "paths.json"), "w") as f:
    json.dump(paths, f)
code, said = run(bad, "--paths-only", "--seed", "1")
check(f"a malformed pose is named ({code}: {said})",
      code == 1 and "phase 4, hold_distance" in said and "[x, y, heading] triples" in said)

sys.exit(1 if failures else 0)
