#!/usr/bin/env bash
# The workstation round trip end to end, against a real sshd on 127.0.0.1
# and a running `corvidd --sim` as the robot: scripts/pull-log copies the
# log (rsync, then only what is new, then scp), corvid-train fits a model
# from the pulled log, scripts/deploy --model hands it back, and the
# daemon's gate takes it; the same model again, a wrong-version and a
# wrong-shape file are refused with their reasons; a segment corrupted on
# the robot fails its CRC check on arrival.
# Usage: tests/workstation_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d "$build/workstation-test.XXXXXX")
sshd_pid=""
corvidd_pid=""
cleanup() {
  [ -z "$corvidd_pid" ] || kill "$corvidd_pid" 2>/dev/null || true
  [ -z "$sshd_pid" ] || kill "$sshd_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "workstation test: FAILED: $*" >&2; exit 1; }
corvidctl=$build/src/corvidctl/corvidctl
corvid_log=$build/src/tools/corvid-log
robot=$work/robot
sock=$robot/control.sock

. "$src/tests/loopback_sshd.sh"
start_loopback_sshd 127.0.0.1
opts=(--ssh-option "Port=$port" --ssh-option "IdentityFile=$work/user_key" --ssh-option "User=$(id -un)"
      --ssh-option "UserKnownHostsFile=$work/known_hosts" --ssh-option "StrictHostKeyChecking=accept-new")

# The robot: exploring, never training by itself, so that only the model
# sent back can change its model.
mkdir -p "$robot"
sed -e 's/^mode = "curriculum"/mode = "explore"/' -e 's/^train_every_frames = 1000$/train_every_frames = 100000000/' \
  "$src/config/corvid.toml" >"$work/corvid.toml"
grep -q 'train_every_frames = 100000000' "$work/corvid.toml" || fail "could not set up the configuration"
"$build/src/daemon/corvidd" --config "$work/corvid.toml" --sim "$src/worlds/thesis-arena.toml" --time-scale 100 --arm \
  --state-dir "$robot" --socket "$sock" >"$work/corvidd.log" 2>&1 &
corvidd_pid=$!
frames() { "$corvidctl" --socket "$sock" --json status 2>/dev/null |
           python3 -c 'import json,sys; print(json.load(sys.stdin)["experience_log"]["frames"])' 2>/dev/null || echo 0; }
deadline=$((SECONDS + 90))
until [ "$(frames)" -ge 1500 ]; do
  [ $SECONDS -lt $deadline ] || { tail "$work/corvidd.log"; fail "the robot did not log 1500 frames in 90 s"; }
  kill -0 "$corvidd_pid" 2>/dev/null || { tail "$work/corvidd.log"; fail "corvidd exited"; }
  sleep 0.2
done

pull() { "$src/scripts/pull-log" 127.0.0.1 "${opts[@]}" --state-dir "$robot" --corvid-log "$corvid_log" "$@"; }

# 1. The first pull copies the log with rsync and checks it.
pull --out "$work/pulled" >"$work/out" 2>&1 || { cat "$work/out"; fail "pull-log failed"; }
grep -q "copied 1 segments from 127.0.0.1 with rsync" "$work/out" || { cat "$work/out"; fail "no rsync copy"; }
ls "$work/pulled"/experience-*.log >/dev/null || fail "no segment pulled"
first=$(stat -c %s "$work/pulled"/experience-*.log)
[ "$first" -gt $((32 + 1500 * 68)) ] || fail "pulled segment of $first bytes is short"
"$corvid_log" summary "$work/pulled" >"$work/summary" || { cat "$work/summary"; fail "summary of the pulled log"; }
grep -q "modes seen (frames): explore" "$work/summary" || { cat "$work/summary"; fail "summary without the mode"; }
echo "workstation test: first pull (rsync, checked): ok"

# 2. Again: only the segment that grew; with --since in the future, nothing.
pull --out "$work/pulled" >"$work/out" 2>&1 || { cat "$work/out"; fail "second pull failed"; }
grep -q "copied 1 segments" "$work/out" || { cat "$work/out"; fail "second pull did not copy the grown segment"; }
[ "$(stat -c %s "$work/pulled"/experience-*.log)" -gt "$first" ] || fail "second pull did not bring the new frames"
pull --out "$work/pulled" --since "tomorrow" >"$work/out" 2>&1 || { cat "$work/out"; fail "--since pull failed"; }
grep -q "nothing new on 127.0.0.1" "$work/out" || { cat "$work/out"; fail "--since tomorrow copied something"; }
# 3. scp where rsync is not wanted.
pull --out "$work/pulled-scp" --no-rsync >"$work/out" 2>&1 || { cat "$work/out"; fail "scp pull failed"; }
grep -q "with scp" "$work/out" || { cat "$work/out"; fail "no scp copy"; }
echo "workstation test: pulls of what is new, --since, scp: ok"

# 4. A model trained on the workstation, sent back: the gate takes it.
"$build/src/tools/corvid-train" fit --log "$work/pulled" --out "$work/model.bin" --hidden 4 --restarts 1 \
  --max-iterations 400 >"$work/fit" 2>&1 || { cat "$work/fit"; fail "corvid-train fit"; }
grep -q "held out the newest 300 pairs" "$work/fit" || { cat "$work/fit"; fail "fit did not hold out the gate's pairs"; }
deploy() { "$src/scripts/deploy" 127.0.0.1 "${opts[@]}" --socket "$sock" --corvidctl "$corvidctl" "$@"; }
deploy --model "$work/model.bin" >"$work/out" 2>&1 || { cat "$work/out" "$work/corvidd.log"; fail "the trained model was refused"; }
grep -Eq "model.bin: accepted: [0-9.]+ % direction accuracy on the newest 300 pairs beats the current model's [0-9.]+ %" \
  "$work/out" || { cat "$work/out"; fail "the answer does not say accepted and why"; }
info=$("$corvidctl" --socket "$sock" --json model info)
python3 - "$info" "$robot/model.bin" <<'PY' || fail "the daemon is not running the loaded model: $info"
import json, sys
m = json.loads(sys.argv[1])
assert m["hidden"] == 4 and m["origin"] == sys.argv[2], m
PY
[ -f "$robot/model.bin" ] || fail "the accepted model was not saved as model.bin"
echo "workstation test: model sent back, verified and taken: ok"

# 5. The same model again does not beat itself: refused, with the figures.
if deploy --model "$work/model.bin" >"$work/out" 2>&1; then fail "a model that does not beat the current one was taken"; fi
grep -Eq "refused: [0-9.]+ % direction accuracy on the newest 300 pairs does not beat the current model's [0-9.]+ %" \
  "$work/out" || { cat "$work/out"; fail "the refusal does not say why"; }
grep -q "did not take the model" "$work/out" || { cat "$work/out"; fail "deploy does not say the model was refused"; }
echo "workstation test: a model that does not beat the current one refused: ok"

# 6. Wrong version and wrong shape: refused for that reason, by corvidctl
#    before sending, and by the daemon itself when sent anyway.
python3 - "$work/model.bin" "$work" <<'PY'
import struct, sys
data = bytearray(open(sys.argv[1], "rb").read())
v4 = bytearray(data); struct.pack_into("<I", v4, 8, 4)
open(sys.argv[2] + "/v4.bin", "wb").write(v4)
shape = bytearray(data); struct.pack_into("<I", shape, 12, 24)
open(sys.argv[2] + "/shape.bin", "wb").write(shape)
PY
if deploy --model "$work/v4.bin" >"$work/out" 2>&1; then fail "a version 4 model was taken"; fi
grep -q "format version 4, this build reads versions 1 to 3" "$work/out" || { cat "$work/out"; fail "no version reason"; }
if "$corvidctl" --socket "$sock" model load "$work/shape.bin" >"$work/out" 2>&1; then fail "a 24-input model was taken"; fi
grep -q "network shape 24->8 does not match this build's 22->8" "$work/out" || { cat "$work/out"; fail "no shape reason"; }
for bad in v4 shape; do
  python3 - "$sock" "$work/$bad.bin" >"$work/reply" <<'PY'
import base64, json, socket, sys
s = socket.socket(socket.AF_UNIX); s.connect(sys.argv[1])
model = base64.b64encode(open(sys.argv[2], "rb").read()).decode()
s.sendall((json.dumps({"request": "model_load", "name": "raw.bin", "model": model}) + "\n").encode())
print(s.makefile().readline())
PY
  python3 - "$bad" "$(cat "$work/reply")" <<'PY' || fail "the daemon took or mis-answered the $bad file: $(cat "$work/reply")"
import json, sys
r = json.loads(sys.argv[2])
want = {"v4": "format version 4", "shape": "network shape 24->8"}[sys.argv[1]]
assert r["ok"] is False and r["accepted"] is False and want in r["reason"], r
PY
done
python3 - "$("$corvidctl" --socket "$sock" --json model info)" "$robot/model.bin" <<'PY' || fail "a refused model changed the model in use"
import json, sys
m = json.loads(sys.argv[1]); assert m["hidden"] == 4 and m["origin"] == sys.argv[2], m
PY
echo "workstation test: wrong version and wrong shape refused with the reason: ok"

# 7. A record corrupted on the robot fails its CRC on arrival and is not kept.
segment=$(ls "$robot"/experience/experience-*.log | head -1)
printf '\377\377\377\377' | dd of="$segment" bs=1 seek=$((32 + 68 * 100 + 24)) conv=notrunc status=none
if pull --out "$work/pulled" >"$work/out" 2>&1; then cat "$work/out"; fail "a corrupt segment passed the check"; fi
grep -q "$(basename "$segment") failed its check on arrival, removed" "$work/out" || { cat "$work/out"; fail "unclear CRC failure"; }
grep -q "records fail their CRC" "$work/out" || { cat "$work/out"; fail "the failure does not name the CRC"; }
[ ! -e "$work/pulled/$(basename "$segment")" ] || fail "the corrupt segment was kept"
echo "workstation test: corrupt record refused on arrival: ok"
echo "workstation test: all passed"
