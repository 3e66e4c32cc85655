#!/usr/bin/env bash
# scripts/sweep: one parameter swept over the same seeds, its curve written
# from the runs' own results.json; each run's protocol records its value
# (and a nominal run records none of the tracks' settings); a bad flag
# fails by name.
# Usage: tests/sweep_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d "$build/sweep-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "sweep test: FAILED: $*" >&2; exit 1; }
sweep() {
  "$src/scripts/sweep" --sim "$build/src/sim/corvid-sim" --world "$src/worlds/thesis-arena.toml" --seeds 2 \
    --jobs 2 --out "$work/$1" "${@:2}" -- --quick --no-oracle --no-generalization
}
sweep dead-zone --param dead-zone --values 0,0.3 >"$work/out" 2>&1 || { cat "$work/out"; fail "the sweep failed"; }
cat "$work/out"
python3 - "$work/dead-zone" <<'PY' || fail "the curve does not say what the runs measured"
import csv, json, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(f"{out}/curve.csv")))
assert [r["dead-zone"] for r in rows] == ["0", "0.3"], rows
for r in rows:
    res = json.load(open(f"{out}/{r['dead-zone']}/results.json"))
    assert res["seeds"] == [1, 2], res["seeds"]
    driven = res["driven_safety"]
    for column, key in (("collisions_per_1000", "collisions_per_1000_steps"), ("min_clearance_m", "min_clearance_m"),
                        ("longest_standstill_s", "longest_standstill_s")):
        assert float(r[column]) == driven[key]["mean"], (column, r[column], driven[key])
        assert float(r[column + "_ci95"]) == driven[key]["ci95"], column
    assert float(r["evaluation_collisions_per_1000"]) == res["phases"][-1]["collisions_per_1000_steps"]["mean"]
    # Every step: the test log's, the learning phases' and the evaluations'.
    steps = res["test_log_safety"]["steps"]["mean"] + sum(p["learning_safety"]["steps"]["mean"] for p in res["phases"])
    assert driven["steps"]["mean"] > steps > 0, (driven["steps"], steps)
    protocol = res["protocol"]
    if r["dead-zone"] == "0":
        assert "track_dead_zone" not in protocol, protocol
    else:
        assert protocol["track_dead_zone"] == 0.3, protocol
PY
grep -q "dead-zone" "$work/out" && grep -q "coll/1000 all" "$work/out" || fail "no curve printed"
if sweep bad --param no-such-flag --values 1 >"$work/bad.out" 2>&1; then fail "an unknown flag was accepted"; fi
grep -q "the run at --no-such-flag 1 failed" "$work/bad.out" || { cat "$work/bad.out"; fail "the failure does not name the run"; }
# The sonar's settings out of their range are refused by name, before a run.
for bad in "inside-minimum-cm 10" "edge-sensitivity 0" "beam-deg 120" "thin-range-scale 0" "multipath 2" \
  "dropout-burst 0.5"; do
  set -- $bad
  if "$build/src/sim/corvid-sim" experiment --world "$src/worlds/thesis-arena.toml" --out "$work/refused" \
    --"$1" "$2" >"$work/refused.out" 2>&1; then
    fail "--$1 $2 was accepted"
  fi
  grep -q -- "--$1: .*not in range" "$work/refused.out" || { cat "$work/refused.out"; fail "--$1 $2: no clear error"; }
done
[ ! -e "$work/refused/results.json" ] || fail "a refused run wrote results"
# A world file's [sonar] and [tracks] give the room its own settings, in the
# protocol; a flag given overrides the file's; a bad one is refused by line.
{ cat "$src/worlds/thesis-arena.toml"; printf '\n[sonar]\nbeam_deg = 55\n[tracks]\ndead_zone = 0.2\n'; } >"$work/glass.toml"
room() {
  "$build/src/sim/corvid-sim" experiment --quick --seeds 1 --jobs 2 --no-oracle --no-generalization \
    --world "$work/glass.toml" --out "$work/$1" "${@:2}" >"$work/$1.out" 2>&1 || { cat "$work/$1.out"; fail "$1"; }
}
room room-file
room room-flag --beam-deg 50
python3 - "$work" <<'PY' || fail "the room's settings are not the protocol's"
import json, sys
protocol = lambda run: json.load(open(f"{sys.argv[1]}/{run}/results.json"))["protocol"]
assert protocol("room-file")["sonar_beam_deg"] == 55 and protocol("room-file")["track_dead_zone"] == 0.2
assert protocol("room-flag")["sonar_beam_deg"] == 50 and protocol("room-flag")["track_dead_zone"] == 0.2
PY
{ cat "$src/worlds/thesis-arena.toml"; printf '\n[sonar]\nmultipath = 2\n'; } >"$work/bad.toml"
if "$build/src/sim/corvid-sim" experiment --world "$work/bad.toml" --out "$work/room-bad" >"$work/room-bad.out" 2>&1; then
  fail "a world file's multipath 2 was accepted"
fi
grep -q "bad.toml:[0-9]*: \[sonar\] multipath: 2 not in range" "$work/room-bad.out" || {
  cat "$work/room-bad.out"
  fail "a world file's bad setting: no file and line"
}
echo "sweep test: all passed"
