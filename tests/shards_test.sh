#!/usr/bin/env bash
# Experiments past one machine: the same seeds run once, as shards with GNU
# parallel on this machine, and as shards over SSH on two "hosts"
# (127.0.0.1 and 127.0.0.2, a throwaway sshd) - three seeds, so one shard
# holds one and the other two - must merge into the same
# results.json, value for value (only the wall-clock timings differ); and
# corvid-sim merge refuses overlapping or disagreeing shards by name.
# Usage: tests/shards_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
sim=$build/src/sim/corvid-sim
work=$(mktemp -d "$build/shards-test.XXXXXX")
sshd_pid=""
cleanup() {
  [ -z "$sshd_pid" ] || kill "$sshd_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "shards test: FAILED: $*" >&2; exit 1; }
command -v parallel >/dev/null || fail "GNU parallel is not installed (scripts/bootstrap installs it)"

# Everything but the timings, keys sorted: equal text means equal values.
values() {
  python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("wall_seconds_per_seed", "training_seconds_per_seed", "plan_step_us"):
    r.pop(k)
print(json.dumps(r, sort_keys=True, indent=1))
PY
}
quick=(--quick)
"$sim" experiment --world "$src/worlds/thesis-arena.toml" --first-seed 3 --seeds 3 --jobs 2 --out "$work/single" \
  "${quick[@]}" >"$work/single.out" 2>&1 || { cat "$work/single.out"; fail "the single run failed"; }
values "$work/single/results.json" >"$work/single.values"

# 1. Two shards side by side on this machine.
"$src/scripts/run-shards" --sim "$sim" --world "$src/worlds/thesis-arena.toml" --first-seed 3 --seeds 3 --shards 2 \
  --out "$work/local" -- "${quick[@]}" >"$work/local.out" 2>&1 || { cat "$work/local.out"; fail "local shards failed"; }
grep -q "merged 3 seeds from 2 shards" "$work/local.out" || { cat "$work/local.out"; fail "no merge"; }
values "$work/local/results.json" >"$work/local.values"
diff -u "$work/single.values" "$work/local.values" >"$work/local.diff" || { head -40 "$work/local.diff"; fail "local shards differ from the single run"; }
for s in 3 4 5; do [ -f "$work/local/seed-$s/paths.json" ] || fail "seed $s's paths were not merged"; done
echo "shards test: two local shards equal the single run: ok"

# 2. Two hosts over SSH.
. "$src/tests/loopback_sshd.sh"
start_loopback_sshd 127.0.0.1 127.0.0.2
printf '1/127.0.0.1\n1/127.0.0.2\n' >"$work/hosts"
ssh_cmd="ssh -p $port -i $work/user_key -o User=$(id -un) -o UserKnownHostsFile=$work/known_hosts -o StrictHostKeyChecking=accept-new -o BatchMode=yes"
"$src/scripts/run-shards" --sim "$sim" --remote-sim "$sim" --hosts "$work/hosts" --ssh "$ssh_cmd" \
  --world "$src/worlds/thesis-arena.toml" --first-seed 3 --seeds 3 --out "$work/remote" -- "${quick[@]}" \
  >"$work/remote.out" 2>&1 || { cat "$work/remote.out" "$work/sshd.log"; fail "shards over SSH failed"; }
grep -q "merged 3 seeds from 2 shards" "$work/remote.out" || { cat "$work/remote.out"; fail "no merge over SSH"; }
grep -q "Accepted publickey" "$work/sshd.log" || fail "the shards did not go through sshd"
values "$work/remote/results.json" >"$work/remote.values"
diff -u "$work/single.values" "$work/remote.values" >"$work/remote.diff" || { head -40 "$work/remote.diff"; fail "SSH shards differ from the single run"; }
echo "shards test: two shards over SSH equal the single run: ok"

# 3. Refusals, each naming the shard and what is wrong.
if "$sim" merge "$work/bad" "$work/single" "$work/local/shard-0" >"$work/out" 2>&1; then fail "overlapping seeds merged"; fi
grep -q "seed 3 is in both $work/single and $work/local/shard-0" "$work/out" || { cat "$work/out"; fail "unclear overlap error"; }
"$sim" experiment --world "$src/worlds/thesis-arena.toml" --first-seed 9 --seeds 1 --jobs 1 --out "$work/other" \
  --specular-deg 50 "${quick[@]}" >/dev/null 2>&1 || fail "the odd shard did not run"
if "$sim" merge "$work/bad" "$work/single" "$work/other" >"$work/out" 2>&1; then fail "a different protocol merged"; fi
grep -q "$work/other differs from $work/single in protocol.sonar_specular_deg: 45" "$work/out" ||
  { cat "$work/out"; fail "unclear protocol error"; }
if "$sim" merge "$work/bad" "$work/nowhere" >"$work/out" 2>&1; then fail "a missing shard merged"; fi
grep -q "cannot read $work/nowhere/results.json" "$work/out" || { cat "$work/out"; fail "unclear missing-shard error"; }
[ ! -e "$work/bad/results.json" ] || fail "a refused merge wrote a result"
echo "shards test: refusals: ok"
echo "shards test: all passed"
