#!/usr/bin/env bash
# What the dashboard costs the board: corvidd's loop jitter on the simulated
# robot in real time, first alone, then with corvidctl dashboard and a
# headless chromium on its page (on the robot the browser runs on a laptop;
# here it shares the CPU, so the second figure is pessimistic), and the
# dashboard's RSS and CPU share over the same window.
# Usage: bench/dashboard_load.sh [BUILD_DIR] [SECONDS]
set -euo pipefail
build=${1:-build/host}
seconds=${2:-60}
bin=$build/src/daemon
ctl=$build/src/corvidctl
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

start_daemon() {
  "$bin/corvidd" --config config/corvid.toml --sim worlds/thesis-arena.toml --time-scale 1 --arm \
    --state-dir "$work/$1" --socket "$work/$1.sock" 2>"$work/$1.log" &
  pids+=($!)
  for _ in $(seq 100); do
    "$ctl/corvidctl" --socket "$work/$1.sock" status >/dev/null 2>&1 && return
    sleep 0.1
  done
  echo "dashboard_load: corvidd did not start; its log:" >&2
  cat "$work/$1.log" >&2
  exit 1
}
loop_figures() {
  "$ctl/corvidctl" --socket "$work/$1.sock" --json status | python3 -c '
import json, sys
s = json.load(sys.stdin)
j, l = s["loop"]["jitter_us"], s["loop"]
print("%d steps, jitter p50 %d us, p99 %d us, max %d us, overruns %d" % (s["steps"], j["p50"], j["p99"], j["max"], l["overruns"]))'
}
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat"; }

start_daemon alone
sleep "$seconds"
echo "corvidd alone:          $(loop_figures alone)"
kill "${pids[0]}"

start_daemon watched
"$ctl/corvidctl" --socket "$work/watched.sock" dashboard --listen 127.0.0.1:0 --world worlds/thesis-arena.toml \
  >"$work/dashboard.out" 2>&1 &
dashboard=$!
pids+=($dashboard)
for _ in $(seq 100); do
  grep -q http "$work/dashboard.out" && break
  sleep 0.1
done
url=$(grep -o 'http://[^ ]*' "$work/dashboard.out")
chromium --headless=new --no-sandbox --disable-gpu --user-data-dir="$work/chromium" \
  --remote-debugging-port=0 "$url" >/dev/null 2>&1 &
pids+=($!)
sleep 2
ticks0=$(cpu_ticks "$dashboard")
sleep "$seconds"
ticks1=$(cpu_ticks "$dashboard")
echo "corvidd with dashboard: $(loop_figures watched)"
hz=$(getconf CLK_TCK)
python3 -c "print(f'corvidctl dashboard:    RSS {$(awk '/VmRSS/ {print $2}' /proc/$dashboard/status) / 1024:.1f} MiB (peak $(awk '/VmHWM/ {print $2}' /proc/$dashboard/status) kB), CPU {100 * ($ticks1 - $ticks0) / $hz / $seconds:.2f} % of one core over ${seconds} s')"
port=${url##*:}
port=${port%/}
echo "browser connections to the dashboard: $(ss -tnH state established "( sport = :$port )" | wc -l)"
