#!/usr/bin/env bash
# The unit as systemd reads it, pointed at the corvidd just built:
#   - systemd-analyze verify accepts it;
#   - its exposure (systemd-analyze security) stays at most kMaxExposure;
#   - devices are allowed by class, never by a path resolved once at start;
#   - every system call corvidd makes on the simulated robot (strace),
#     from start-up through a training that saves its model to an orderly
#     stop that exits 0, is one its SystemCallFilter= lets through.
# Without systemd-analyze the test is skipped (exit 77, ctest's SKIP_RETURN_CODE),
# which the ctest summary shows: it never passes unverified.
set -euo pipefail
corvidd=$1 src=$2 work=$3 cross=${4:-0}
max_exposure=1.5
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "systemd unit test: SKIPPED: systemd-analyze is not installed"
  exit 77
fi
fail() { echo "systemd unit test: FAILED: $*" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
unit=$work/corvid.service
stop_helper=$(dirname "$corvidd")/corvid-stop
sed -e "s|ExecStart=/usr/bin/corvidd|ExecStart=$corvidd|" -e "s|ExecStopPost=-+/usr/bin/corvid-stop|ExecStopPost=-+$stop_helper|" \
  "$src/systemd/corvid.service" >"$unit"
grep -q "^ExecStopPost=-+$stop_helper --config /etc/corvid/corvid.toml$" "$unit" ||
  fail "no ExecStopPost= running corvid-stop outside the sandbox: nothing would stop the tracks after a crash, or late"
systemd-analyze verify "$unit"

(cd "$work" && systemd-analyze security --offline=yes --no-pager corvid.service) >"$work/security.txt" 2>&1 || true
exposure=$(sed -n 's/.*Overall exposure level for corvid.service: \([0-9.]*\).*/\1/p' "$work/security.txt")
[ -n "$exposure" ] || fail "no exposure level in systemd-analyze security's output: $(tail -3 "$work/security.txt")"
echo "systemd-analyze security: exposure $exposure (at most $max_exposure)"
awk -v e="$exposure" -v m="$max_exposure" 'BEGIN { exit !(e <= m) }' ||
  fail "exposure $exposure is over $max_exposure:
$(grep '✗' "$work/security.txt")"

if grep -n '^DeviceAllow=/dev/' "$unit"; then
  fail "DeviceAllow= by path is resolved once at start: a device that appears later stays denied; allow its class (char-NAME)"
fi
grep -q '^DeviceAllow=char-i2c rw' "$unit" || fail "the I2C buses are not allowed (DeviceAllow=char-i2c rw)"

# The filter, expanded: each group or call named, then the lines in order.
expand() {
  systemd-analyze syscall-filter --no-pager "$1" | tail -n +2 | sed 's/^ *//' | grep -v '^#' | grep -v '^$' |
    while read -r name; do
      case $name in @*) expand "$name" ;; *) echo "$name" ;; esac
    done
}
# As systemd reads them, in order: the first (an allow list) sets the
# filter, each later line adds its calls, or with "~" takes them away.
: >"$work/filter"
while read -r list; do
  for g in ${list#\~}; do expand "$g"; done | sort -u >"$work/line"
  case $list in
    ~*) comm -23 "$work/filter" "$work/line" >"$work/next" ;;
    *) sort -u "$work/filter" "$work/line" >"$work/next" ;;
  esac
  mv "$work/next" "$work/filter"
done <<LISTS
$(sed -n 's/^SystemCallFilter=//p' "$unit")
LISTS

# A cross-built corvidd runs under qemu-user, whose system calls are the
# emulator's, not corvidd's: the host preset checks the filter against the
# same source.
# Exit 77, a skip that tests/allowed-skips must name for the preset.
if [ "$cross" = 1 ]; then
  echo "systemd unit test: SKIPPED: cross-built corvidd: its system calls are checked in the host preset, not under qemu"
  exit 77
fi
command -v strace >/dev/null 2>&1 || fail "strace is not installed (scripts/bootstrap installs it)"
# corvidd on the simulated robot through start-up, the loop, a training
# that saves its model (a small one, soon: the calls are the same) and an
# orderly stop.
sim=$work/sim
mkdir -p "$sim"
sed -e 's/^train_every_frames = .*/train_every_frames = 150/' -e 's/^min_pairs = .*/min_pairs = 50/' \
  -e 's/^hidden_sizes = .*/hidden_sizes = [2]/' -e 's/^restarts = .*/restarts = 1/' \
  -e 's/^max_iterations = .*/max_iterations = 50/' -e 's/^verify_pairs = .*/verify_pairs = 30/' \
  "$src/config/corvid.toml" >"$sim/corvid.toml"
# LeakSanitizer cannot work under ptrace (the asan suite's other entries
# check for leaks): off here, so that the exit status is corvidd's own.
ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" strace -f -qq -o "$sim/strace" "$corvidd" --config "$sim/corvid.toml" \
  --sim "$src/worlds/thesis-arena.toml" --time-scale 20 --arm --state-dir "$sim/state" --socket "$sim/control.sock" \
  2>"$sim/corvidd.log" &
strace_pid=$!
deadline=$((SECONDS + 120))
until grep -q 'new model in use' "$sim/corvidd.log"; do
  kill -0 "$strace_pid" 2>/dev/null || fail "corvidd ended before its first model: $(tail -3 "$sim/corvidd.log")"
  if [ "$SECONDS" -ge "$deadline" ]; then
    kill -KILL "$strace_pid" 2>/dev/null || true
    fail "no model trained and saved within 120 s: $(tail -3 "$sim/corvidd.log")"
  fi
  sleep 0.2
done
corvidd_pid=$(pgrep -P "$strace_pid") || fail "corvidd is not strace's child"
kill -TERM "$corvidd_pid"
# strace exits with the traced program's status.
status=0
wait "$strace_pid" || status=$?
[ "$status" -eq 0 ] || fail "corvidd exited $status after SIGTERM: $(tail -3 "$sim/corvidd.log")"
sed -n 's/^[0-9]* *\([a-z_0-9]*\)(.*/\1/p' "$sim/strace" | sort -u >"$sim/called"
grep -qx fsync "$sim/called" || grep -qx fdatasync "$sim/called" || fail "strace saw no fsync: the model save was not traced"
missing=$(comm -23 "$sim/called" "$work/filter" | grep -v '^exit$' || true)
[ -z "$missing" ] || fail "corvidd calls what SystemCallFilter= refuses: $missing"
echo "SystemCallFilter= allows all $(wc -l <"$sim/called") system calls corvidd made, training and saving included"
