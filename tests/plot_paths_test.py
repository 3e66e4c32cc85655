#!/usr/bin/python3
"""scripts/plot-experiment's path figure against the hand-made fixture
tests/data/paths/seed-3/paths.json, its comparison figure against a
hand-made compare.json, and its errors for missing or malformed files.
Usage: tests/plot_paths_test.py SOURCE_DIR WORK_DIR"""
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



def learner(name, default, base):
    phases = [{"phase": n, "goals": {g: {"mean": base + 0.1 * n, "ci95": 0.05} for g in
                                     ("hold_distance", "maximize_distances", "keep_forward_distance")}}
              for n in (1, 2, 3, 4)]
    return {"learner": name, "default": default, "phases": phases}


compare = {"world": "w", "seeds": [1, 2, 3], "baseline": "thesis",
           "oracle_level": {g: {"best": 0.0} for g in ("hold_distance", "maximize_distances", "keep_forward_distance")},
           "learners": [learner("thesis", True, -1.0), learner("risk", False, -0.8), learner("progress", False, -0.9)]}
several = os.path.join(work, "compare")
os.makedirs(several)
with open(os.path.join(several, "compare.json"), "w") as f:
    json.dump(compare, f)
code, said = run(several)
check(f"a comparison is drawn, every learner named, the default marked ({code}: {said})",
      code == 0 and "3 learners (thesis (corvid's default), risk, progress)" in said)
png = os.path.join(several, "rewards.png")
check("the comparison's rewards.png is written", os.path.exists(png))
if os.path.exists(png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    pixels = matplotlib.image.imread(png)
    # matplotlib's default cycle: blue, orange, green for the three learners.
    for name, rgb in (("thesis", (0.12, 0.47, 0.71)), ("risk", (1.0, 0.5, 0.05)), ("progress", (0.17, 0.63, 0.17))):
        near = (abs(pixels[:, :, 0] - rgb[0]) < 0.05) & (abs(pixels[:, :, 1] - rgb[1]) < 0.05) & \
               (abs(pixels[:, :, 2] - rgb[2]) < 0.05)
        check(f"{name}'s line is drawn ({near.sum()} pixels of its colour)", near.sum() > 200)
del compare["learners"][1]["phases"][2]["goals"]["maximize_distances"]
with open(os.path.join(several, "compare.json"), "w") as f:
    json.dump(compare, f)
code, said = run(several)
check(f"a malformed comparison is named ({code}: {said})",
      code == 1 and "cannot read" in said and "maximize_distances" in said)

sys.exit(1 if failures else 0)
