#!/usr/bin/env bash
# The robot's life on the robot in a box (scripts/robot-vm): an armhf
# bookworm machine with systemd under qemu-system-arm receives this build's
# armhf package through scripts/deploy, as the robot does, and lives
# through what a robot lives through, in one boot of a fresh copy of the
# image: install and start, status, reloads (one applied, one refused), a
# stalled loop killed by the watchdog, a kill -9, a pulled log and a model
# sent back through the gate, an upgrade, a purge. Ends with the figures:
# image build, boot, each stage's time, the loop's jitter and step time in
# the VM (emulated: not a board's figures) and systemd-analyze security.
# The Sabertooth's wire is a real guest tty (a PCI 16550 the guest's 8250
# driver drives) whose other end the host records byte by byte
# (tests/sabertooth_wire.py): every kind of kill of corvidd is followed by
# the stop on that wire, timed on the host. The sonars' bus is a real
# kernel I2C adapter too: i2c-stub, opened by the service as its user.
# No qemu-system-arm, no image, no boot: the test fails, it does not skip.
# Usage: tests/robot_vm_test.sh BUILD_DIR SOURCE_DIR EMULATOR...
#   EMULATOR: how this build's armhf tools run here (qemu-arm -L ...), for
#   corvid-log and corvid-train on the workstation side.
set -euo pipefail
build=$1
src=$2
shift 2
emulator=("$@")
work=$(mktemp -d "$build/robot-vm-test.XXXXXX")
vm() { "$src/scripts/robot-vm" --dir "$work/machine" "$@"; }
cleanup() {
  [ -z "${recorder:-}" ] || kill "$recorder" 2>/dev/null || true
  vm stop >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
# ctest's TIMEOUT kills this shell without its EXIT trap, and qemu (in a
# session of its own, -daemonize) would outlive it: a guard in a session of
# its own waits for this shell to end and stops the machine in any case.
setsid bash -c 'while kill -0 "$1" 2>/dev/null; do sleep 2; done; "$2" --dir "$3" stop' guard $$ \
  "$src/scripts/robot-vm" "$work/machine" </dev/null >/dev/null 2>&1 &
fail() {
  echo "robot vm test: FAILED: $*" >&2
  vm ssh journalctl -u corvid -n 30 --no-pager >&2 2>/dev/null || true
  exit 1
}
t0=$SECONDS
stage_start=$SECONDS
figures=()
stage() {
  figures+=("$(printf '%-28s %4d s' "$1" $((SECONDS - stage_start)))")
  echo "robot vm test: $1: ok ($((SECONDS - stage_start)) s)"
  stage_start=$SECONDS
}

# The workstation's tools: this build's, run through the emulator.
for tool in corvid-log corvid-train; do
  printf '#!/bin/sh\nexec %s %s "$@"\n' "$(printf '%q ' "${emulator[@]}")" "$build/src/tools/$tool" >"$work/$tool"
  chmod +x "$work/$tool"
done

# The package this build made (scripts/test runs cpack before ctest); made
# here when it is missing or older than the build.
deb=$(ls -t "$build"/corvid_*_armhf.deb 2>/dev/null | head -1 || true)
if [ -z "$deb" ] || [ "$deb" -ot "$build/src/daemon/corvidd" ]; then
  cpack --config "$build/CPackConfig.cmake" -B "$work/pkg" >/dev/null
  deb=$(ls "$work"/pkg/corvid_*_armhf.deb)
fi
version=$(dpkg-deb -f "$deb" Version)

# 1. The machine: the cached image (built now if missing), a fresh
#    copy-on-write disk, one boot.
vm build --package "$deb" >"$work/build.out" 2>&1 || { cat "$work/build.out"; fail "the image was not built"; }
grep -E "image (built|up to date)" "$work/build.out"
build_line=$(grep -o "image built in [0-9]* s" "$work/build.out" || echo "image cached")
figures+=("$(printf '%-28s %s' "image" "$build_line")")
stage_start=$SECONDS
vm start --fresh --package "$deb" --serial-socket "$work/uart.sock" >"$work/start.out" 2>&1 ||
  { cat "$work/start.out"; fail "the VM did not boot"; }
wire=$work/wire.txt
python3 "$src/tests/sabertooth_wire.py" record "$work/uart.sock" "$wire" &
recorder=$!
stage "boot to SSH"
ssh_opts=()
while read -r o; do ssh_opts+=(--ssh-option "$o"); done < <(vm ssh-options)
deploy() { "$src/scripts/deploy" 127.0.0.1 "${ssh_opts[@]}" "$@"; }
on() { vm ssh "$@"; }
[ "$(on dpkg --print-architecture)" = armhf ] || fail "the VM is not armhf"
# restrict=on: the guest reaches nothing outside. Probed at a listener on
# this host, which the host itself reaches and which QEMU's user network
# would hand the guest as 10.0.2.2 without restrict=on (a public address
# proves nothing from a machine that may reach none).
python3 -u -c '
import socket, sys
s = socket.socket(); s.bind(("127.0.0.1", 0)); s.listen(4); s.settimeout(60)
print(s.getsockname()[1])
while True:
    try: s.accept()[0].close()
    except OSError: break
    print("accepted")' >"$work/probe.out" &
probe=$!
until [ -s "$work/probe.out" ]; do sleep 0.1; done
probe_port=$(head -1 "$work/probe.out")
python3 -c "import socket; socket.create_connection(('127.0.0.1', $probe_port), 5).close()" ||
  fail "the host's own probe listener is not reachable"
until grep -q accepted "$work/probe.out"; do sleep 0.1; done
if on timeout 5 bash -c "exec 3<>/dev/tcp/10.0.2.2/$probe_port" 2>/dev/null; then fail "the guest reached the host"; fi
sleep 1
[ "$(grep -c accepted "$work/probe.out")" -eq 1 ] || fail "the guest's connection reached the host's listener"
kill "$probe" 2>/dev/null || true

status_json() { on corvidctl --json status; }
field() { python3 -c 'import json,sys; v=json.load(sys.stdin)
for k in sys.argv[1].split("."): v=v[k]
print(v)' "$1"; }
main_pid() { on systemctl show -p MainPID --value corvid; }
wait_active() {
  local deadline=$((SECONDS + 120))
  until on systemctl is-active --quiet corvid; do
    [ $SECONDS -lt $deadline ] || fail "corvid not active within 120 s"
    sleep 1
  done
}
# The loop's period as the guest's own clock sees it, over 6 s.
check_period() {
  local out
  out=$(on 'corvidctl --json status; date +%s.%N; sleep 6; corvidctl --json status; date +%s.%N')
  python3 - "$out" <<'PY' || fail "steps do not advance every 0.3 s"
import json, sys
lines = sys.argv[1].splitlines()
a, ta, b, tb = json.loads(lines[0]), float(lines[1]), json.loads(lines[2]), float(lines[3])
steps = b["steps"] - a["steps"]
assert steps > 0, "no steps"
period = (tb - ta) / steps
print(f"robot vm test: {steps} steps in {tb - ta:.2f} s: {period * 1000:.0f} ms a step")
assert 0.27 <= period <= 0.33, period
PY
}

# 2. The unit as shipped, pointed at the simulated robot by a drop-in only.
on 'mkdir -p /etc/systemd/system/corvid.service.d && cat >/etc/systemd/system/corvid.service.d/simulated.conf' <<'UNIT'
[Service]
ExecStart=
ExecStart=/usr/bin/corvidd --config /etc/corvid/corvid.toml --sim /usr/share/corvid/worlds/thesis-arena.toml
UNIT
deploy --package "$deb" >"$work/out" 2>&1 || { cat "$work/out"; fail "deploy of the armhf package"; }
grep -q "corvidd: running on the simulated robot" "$work/out" || { cat "$work/out"; fail "deploy did not show the status"; }
on getent passwd corvid >/dev/null || fail "postinst did not create the corvid user"
[ "$(on systemctl is-enabled corvid)" = enabled ] || fail "postinst did not enable the service"
[ "$(on ps -o user= -p "$(main_pid)")" = corvid ] || fail "corvidd does not run as corvid"
on cmp -s /lib/systemd/system/corvid.service /dev/stdin <"$src/systemd/corvid.service" || fail "the unit is not the one shipped"
# Type=notify: active only after READY=1; STATUS= comes the same way.
[ "$(on systemctl show -p Type --value corvid)" = notify ] || fail "not Type=notify"
[ -n "$(on systemctl show -p StatusText --value corvid)" ] || fail "no STATUS= from sd_notify"
# A first install comes up disarmed, saying so, until an operator arms it.
s=$(status_json)
[ "$(field armed <<<"$s")" = False ] || fail "a first install started armed"
field disarmed_reason <<<"$s" | grep -q "not armed: a first start" || fail "first install: $(field disarmed_reason <<<"$s")"
on systemctl show -p StatusText --value corvid | grep -q "not armed" || fail "STATUS= does not say it is not armed"
on corvidctl arm >/dev/null || fail "corvidctl arm"
[ "$(status_json | field armed)" = True ] || fail "corvidctl arm did not arm"
ready_us=$(( $(on systemctl show -p ActiveEnterTimestampMonotonic --value corvid) -
             $(on systemctl show -p ExecMainStartTimestampMonotonic --value corvid) ))
figures+=("$(printf '%-28s %4d.%01d s' "corvidd start to READY" $((ready_us / 1000000)) $((ready_us / 100000 % 10)))")
check_period
# The unit's system call filter lets corvidd do what it asks of it: give
# the control socket to its group.
if on journalctl -u corvid --no-pager | grep "cannot give"; then fail "the socket's group was refused under the unit"; fi
stage "deploy, READY, 0.3 s steps"

# 3. Configuration: a runtime key applied by reload; a restart-only key
#    refused, and the refusal reaches the user.
sed -e 's/^mode = "curriculum"/mode = "explore"/' -e 's/^train_every_frames = 1000$/train_every_frames = 100000000/' \
  -e 's/^verify_pairs = 300$/verify_pairs = 100/' -e 's/^min_pairs = 100$/min_pairs = 50/' \
  "$src/config/corvid.toml" >"$work/robot.toml"
sed 's/^epsilon = 0.0$/epsilon = 0.25/' "$work/robot.toml" >"$work/epsilon.toml"
deploy --package "$deb" --config "$work/epsilon.toml" >"$work/out" 2>&1 || { cat "$work/out"; fail "deploy --config"; }
grep -q "already installed on 127.0.0.1; only the configuration changes" "$work/out" || { cat "$work/out"; fail "the same version was installed again"; }
grep -q "applied controller.epsilon" "$work/out" || { cat "$work/out"; fail "the reload did not say epsilon was applied"; }
[ "$(status_json | field epsilon)" = 0.25 ] || fail "epsilon not in force after the reload"
[ "$(status_json | field mode)" = explore ] || fail "mode not in force after the reload"
sed 's/^period_ms = 300$/period_ms = 400/' "$work/epsilon.toml" >"$work/period.toml"
if deploy --package "$deb" --config "$work/period.toml" >"$work/out" 2>&1; then
  cat "$work/out"; fail "a restart-only key went through a reload silently"
fi
grep -q "refused controller.period_ms (needs a restart)" "$work/out" || { cat "$work/out"; fail "the refusal did not reach the user"; }
[ "$(status_json | field loop.period_ms)" = 300 ] || fail "the refused period was applied"
deploy --package "$deb" --config "$work/epsilon.toml" >"$work/out" 2>&1 || { cat "$work/out"; fail "deploy of the good file again"; }
stage "reload applied and refused"

# 4. A stalled loop: the watchdog kills it, systemd restarts it; then a
#    kill -9. Each comes back disarmed, saying why; an operator arms it.
restarted_disarmed() {
  local old=$1 what=$2 deadline=$((SECONDS + 90)) pid
  while :; do
    pid=$(main_pid)
    [ "$pid" != 0 ] && [ "$pid" != "$old" ] && on systemctl is-active --quiet corvid && break
    [ $SECONDS -lt $deadline ] || fail "$what: not restarted within 90 s"
    sleep 1
  done
  local s
  s=$(status_json)
  [ "$(field armed <<<"$s")" = False ] || fail "$what: came back armed"
  field disarmed_reason <<<"$s" | grep -q "did not stop cleanly" || fail "$what: no reason given: $(field disarmed_reason <<<"$s")"
}
comes_back_disarmed() {
  restarted_disarmed "$@"
  on corvidctl arm >/dev/null
}
restarts=$(on systemctl show -p NRestarts --value corvid)
pid=$(main_pid)
on kill -STOP "$pid"
comes_back_disarmed "$pid" "SIGSTOP"
on journalctl -u corvid --no-pager | grep -q "Watchdog timeout" || fail "SIGSTOP: not the watchdog that ended it"
[ "$(on systemctl show -p NRestarts --value corvid)" -gt "$restarts" ] || fail "SIGSTOP: systemd did not count a restart"
stage "watchdog restart"
pid=$(main_pid)
on kill -9 "$pid"
comes_back_disarmed "$pid" "kill -9"
stage "kill -9 restart"

# 5. The log home, a model back through the gate.
# Enough frames on disk, over every run so far (68 bytes each), for a
# fit that holds out the gate's 100 newest pairs.
frames_on_disk() { on 'cat /var/lib/corvid/experience/experience-*.log | wc -c' | awk '{print int($1 / 68)}'; }
deadline=$((SECONDS + 300))
until [ "$(frames_on_disk)" -ge 600 ]; do
  [ $SECONDS -lt $deadline ] || fail "the robot did not log 600 frames"
  sleep 5
done
pull() { "$src/scripts/pull-log" 127.0.0.1 "${ssh_opts[@]}" --corvid-log "$work/corvid-log" --out "$work/pulled" "$@"; }
pull >"$work/out" 2>&1 || { cat "$work/out"; fail "pull-log"; }
grep -q "copied [0-9]* segments from 127.0.0.1 with scp" "$work/out" || { cat "$work/out"; fail "pull-log copied nothing"; }
"$work/corvid-log" verify "$work/pulled" >"$work/out" 2>&1 || { cat "$work/out"; fail "corvid-log verify refused the pulled log"; }
"$work/corvid-train" fit --log "$work/pulled" --out "$work/model.bin" --hidden 4 --restarts 1 --max-iterations 400 \
  --hold-out-newest 100 >"$work/fit" 2>&1 || { cat "$work/fit"; fail "corvid-train fit"; }
deploy --model "$work/model.bin" >"$work/out" 2>&1 || { cat "$work/out"; fail "the model did not pass the gate"; }
grep -Eq "accepted: [0-9.]+ % direction accuracy" "$work/out" || { cat "$work/out"; fail "no verdict from the gate"; }
model_sha=$(on sha256sum /var/lib/corvid/model.bin | cut -d' ' -f1)
stage "pull-log, model through gate"

# 6. An upgrade to a newer build keeps the edited conffile, the log, the model.
dpkg-deb -R "$deb" "$work/newer"
sed -i "s/^Version: .*/Version: $version+1/" "$work/newer/DEBIAN/control"
dpkg-deb -b "$work/newer" "$work/corvid_newer_armhf.deb" >/dev/null
log_before=$(on 'cd /var/lib/corvid/experience && stat -c "%n %s" experience-*.log')
deploy --package "$work/corvid_newer_armhf.deb" >"$work/out" 2>&1 || { cat "$work/out"; fail "the upgrade"; }
[ "$(on "dpkg-query -W -f '\${Version}' corvid")" = "$version+1" ] || fail "the newer version is not installed"
on cat /etc/corvid/corvid.toml | cmp -s - "$work/epsilon.toml" || fail "the upgrade replaced the edited conffile"
[ "$(on sha256sum /var/lib/corvid/model.bin | cut -d' ' -f1)" = "$model_sha" ] || fail "the upgrade lost the model"
while read -r name size; do
  now=$(on stat -c %s "/var/lib/corvid/experience/$name" </dev/null 2>/dev/null || echo 0)
  [ "$now" -ge "$size" ] || fail "the upgrade lost log segment $name ($size -> $now bytes)"
done <<<"$log_before"
[ "$(status_json | field model.origin)" = /var/lib/corvid/model.bin ] || fail "after the upgrade the model in use is not the loaded one"
# An upgrade is a new start: disarmed though the robot was armed before it.
[ "$(status_json | field armed)" = False ] || fail "the upgrade left the robot armed"
stage "upgrade keeps conffile, log, model"

# 7. The tracks stop whatever kills corvidd: the simulated robot's sonars,
#    the real motor driver code on the guest's /dev/ttyS0, and for each kind
#    of kill the stop on the wire within 1 s, counted on the host. The guest
#    writes a marker byte (root may open the tty corvidd holds exclusively)
#    just before each kill, so the time is the host's alone.
sed 's|^port = "/dev/ttyO0"|port = "/dev/ttyS0"|' "$work/epsilon.toml" >"$work/uart.toml"
grep -q '^port = "/dev/ttyS0"' "$work/uart.toml" || fail "the shipped configuration's serial port changed; update this test"
on 'cat >/etc/systemd/system/corvid.service.d/simulated.conf' <<'UNIT'
[Service]
ExecStart=
ExecStart=/usr/bin/corvidd --config /etc/corvid/corvid.toml --sim /usr/share/corvid/worlds/thesis-arena.toml --real-motor-driver
UNIT
on 'cat >/etc/corvid/corvid.toml' <"$work/uart.toml"
on 'systemctl daemon-reload && systemctl restart corvid'
wait_active
stops=()
# Armed, driving: a packet that moves a track on the wire since now.
drive() {
  local since deadline=$((SECONDS + 90))
  since=$(date +%s%N)
  on corvidctl arm >/dev/null
  until python3 "$src/tests/sabertooth_wire.py" moving "$wire" "$since"; do
    [ $SECONDS -lt $deadline ] || fail "$1: the tracks did not move on the wire within 90 s of arming"
    sleep 1
  done
}
# KIND, the guest's command that kills (after the marker), and how long
# after the marker the kill is due (the watchdog's 5 s).
kill_and_count() {
  local what=$1 command=$2 due_ms=$3 pid since mark until result
  drive "$what"
  pid=$(main_pid)
  since=$(date +%s%N)
  # The marker from a subshell: the ssh session's shell leads its session,
  # so a tty it opened would become its terminal and be hung up (every
  # descriptor on it then failing) when it exits.
  # The pid is looked up before the marker: systemctl under emulation takes
  # hundreds of ms, during which corvidd would go on (and feed the
  # watchdog) after the marker.
  on "main=\$(systemctl show -p MainPID --value corvid); (printf '\\377' >/dev/ttyS0); $command"
  restarted_disarmed "$pid" "$what"
  until=$(date +%s%N)
  mark=$(python3 "$src/tests/sabertooth_wire.py" marker "$wire" "$since") || fail "$what: no marker on the wire"
  # From the marker: a frozen corvidd sends nothing more, so the first
  # stop after it is the one its end brought, however long the kill took.
  result=$(python3 "$src/tests/sabertooth_wire.py" stopped "$wire" "$mark" "$until")
  [ "$(field moving_before <<<"$result")" = True ] || fail "$what: the tracks were not moving when it was killed: $result"
  local ms
  ms=$(field stop_ms <<<"$result")
  [ "$ms" != None ] || fail "$what: no stop on the wire after the kill"
  # The watchdog's kill is due WatchdogSec after the last feed, which came
  # at most a step before the marker: up to 300 ms before this, so the
  # figure may be short by that much.
  ms=$(python3 -c "import sys; print(float(sys.argv[1]) - int(sys.argv[2]))" "$ms" "$due_ms")
  local limit_ms=1000
  [ "$due_ms" -eq 0 ] || limit_ms=700
  python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= int(sys.argv[2]) else 1)" "$ms" "$limit_ms" ||
    fail "$what: the stop came $ms ms after the kill (at most $limit_ms)"
  # The stop watcher's own line (ExecStopPost='s names the service result).
  on journalctl -u corvid --no-pager | grep -q "corvid-stop: tracks stopped on /dev/ttyS0 (corvidd (pid $pid) ended)" ||
    fail "$what: the stop watcher corvidd started did not stop the tracks"
  stops+=("$(printf '%-28s %6.0f ms' "stop after $what" "$ms")")
}
kill_and_count "SIGKILL" 'kill -KILL $main' 0
kill_and_count "SIGSEGV" 'kill -SEGV $main' 0
kill_and_count "watchdog kill" 'kill -STOP $main' 5000
# The OOM killer as the unit's MemoryMax= calls it when corvidd grows: a
# limit 128 KiB over what the unit uses, then a training, whose pairs
# cross it; the unit's limit back once corvidd is gone, for the restart.
# (Lowering the limit below the use instead kills every process of the
# unit, the waiting corvid-stop too: not what a growing corvidd meets.)
kill_and_count "OOM kill" 'old=$main
cur=$(cat /sys/fs/cgroup/system.slice/corvid.service/memory.current)
systemctl set-property --runtime corvid MemoryMax=$((cur + 131072)); corvidctl train >/dev/null
for i in $(seq 1 300); do [ "$(systemctl show -p MainPID --value corvid)" != "$old" ] && break; sleep 0.1; done
systemctl set-property --runtime corvid MemoryMax=128M' 0
on journalctl -u corvid --no-pager | grep -q "oom-kill" || fail "OOM kill: systemd did not see the OOM killer"
figures+=("${stops[@]}")
stage "a stop after every kill"

# 8. The sonars on a bus the guest's kernel drives, opened by the service
#    as its own user: i2c-stub (the image's recipe builds it) puts a chip
#    at each sonar's address, whose range registers i2cset fills, and
#    corvidd runs the shipped unit on the real drivers alone (no --sim).
#    Its status must show those ranges. The stub speaks SMBus only, so the
#    register reads go as SMBus I2C-block reads.
addresses=$(sed -n 's/^addresses = \[\(.*\)\]$/\1/p' "$work/uart.toml" | tr -d ' ')
[ "$(tr ',' '\n' <<<"$addresses" | wc -l)" -eq 8 ] || fail "the shipped configuration's sonar addresses changed; update this test"
on "modprobe i2c-stub chip_addr=$addresses" || fail "i2c-stub did not load"
on udevadm settle
bus=$(on 'grep -l "^SMBus stub driver$" /sys/class/i2c-dev/*/name' | awk -F/ '{print $(NF-1)}')
[ -n "$bus" ] || fail "no i2c-dev node for i2c-stub"
[ "$(on stat -c %G:%a "/dev/$bus")" = i2c:660 ] || fail "/dev/$bus is $(on stat -c %G:%a "/dev/$bus"), not the i2c group's (the package's udev rule)"
expected=()
i=0
for a in ${addresses//,/ }; do
  cm=$((40 + 10 * i))
  on "i2cset -y ${bus#i2c-} $a 2 0 && i2cset -y ${bus#i2c-} $a 3 $cm" || fail "i2cset on $bus at $a"
  expected+=("$cm")
  i=$((i + 1))
done
sed "s|^bus = \"/dev/i2c-3\"|bus = \"/dev/$bus\"|" "$work/uart.toml" >"$work/stub.toml"
grep -q "^bus = \"/dev/$bus\"" "$work/stub.toml" || fail "the shipped configuration's bus changed; update this test"
on 'cat >/etc/corvid/corvid.toml' <"$work/stub.toml"
# The drop-in stays (the purge below must leave it) but no longer changes
# the command: the shipped one, every device real.
on 'printf "[Service]\n" >/etc/systemd/system/corvid.service.d/simulated.conf'
on 'systemctl daemon-reload && systemctl restart corvid'
wait_active
[ "$(on ps -o user= -p "$(main_pid)")" = corvid ] || fail "corvidd on the stub bus does not run as corvid"
deadline=$((SECONDS + 60))
until status_json | python3 -c 'import json, sys
sonars = json.load(sys.stdin)["devices"]["sonars"]
sys.exit(0 if all(s["readings"] >= 10 for s in sonars) else 1)'; do
  [ $SECONDS -lt $deadline ] || fail "the sonars on $bus were not read 10 times each within 60 s: $(status_json)"
  sleep 1
done
status_json | python3 -c 'import json, sys
d = json.load(sys.stdin)["devices"]
want = [int(c) / 100 for c in sys.argv[1:]]
got = [s["distance_m"] for s in d["sonars"]]
status = [s["status"] for s in d["sonars"]]
bus = d["bus"]["name"]
print(f"robot vm test: sonars on {bus}: {got} m, {status}")
assert got == want, (got, want)
assert status == ["ok"] * 8, status
assert not d["bus"]["down"], d["bus"]' "${expected[@]}" || fail "corvidd did not read the ranges i2c-stub holds"
figures+=("$(printf '%-28s %s' "sonars on i2c-stub" "8 read as corvid on /dev/$bus")")
stage "sonars on the kernel's i2c-stub"

# 9. The figures from inside, then systemd's view of the unit's exposure.
s=$(status_json)
jitter="p50 $(field loop.jitter_us.p50 <<<"$s") us, p99 $(field loop.jitter_us.p99 <<<"$s") us, max $(field loop.jitter_us.max <<<"$s") us"
step="p50 $(field loop.duration_us.p50 <<<"$s") us, p99 $(field loop.duration_us.p99 <<<"$s") us, max $(field loop.duration_us.max <<<"$s") us"
security=$(on systemd-analyze security corvid.service --no-pager | tail -1)
echo "$security" | grep -q "Overall exposure level for corvid.service" || fail "no systemd-analyze security score"

# 10. Purge: what Debian policy says goes, goes; nothing else.
on apt-get purge -y -qq corvid >"$work/out" 2>&1 || { cat "$work/out"; fail "apt-get purge"; }
on test ! -e /usr/bin/corvidd || fail "purge left corvidd"
on test ! -e /etc/corvid/corvid.toml || fail "purge left the conffile"
on test ! -e /var/lib/corvid || fail "purge left /var/lib/corvid"
on test ! -e /etc/systemd/system/multi-user.target.wants/corvid.service || fail "purge left the service enabled"
on systemctl is-active --quiet corvid && fail "corvid still running after purge"
on test -f /etc/systemd/system/corvid.service.d/simulated.conf || fail "purge removed the administrator's drop-in"
on getent passwd corvid >/dev/null || fail "purge removed the system user (policy: system users stay)"
stage "purge"

echo "robot vm test: figures (qemu-system-arm TCG, Cortex-A15, -smp 1: emulated, not the board's):"
printf '  %s\n' "${figures[@]}"
echo "  loop jitter in the VM        $jitter"
echo "  plan step in the VM          $step"
echo "  systemd-analyze security     ${security#*corvid.service: }"
echo "  whole life test              $((SECONDS - t0)) s"
echo "robot vm test: all passed"
