#!/usr/bin/env bash
# Sources each installed bash completion and asks it what it offers, as
# bash does on TAB: COMP_WORDS/COMP_CWORD set, the function from
# `complete -p` called, COMPREPLY compared.
# Usage: tests/completion_test.sh SOURCE_DIR
set -uo pipefail
dir=$1/completions
status=0
fail() { echo "completion test: FAILED: $*" >&2; status=1; }
for program in corvidctl srf02-tool corvid-train corvid-log; do
  # shellcheck disable=SC1090
  . "$dir/$program" || fail "$program: does not source"
  complete -p "$program" >/dev/null 2>&1 || fail "$program: no completion registered"
done
# expect "WANTED WORDS" command words... (the last word is the one being completed)
expect() {
  local want=$1; shift
  COMP_WORDS=("$@"); COMP_CWORD=$((${#COMP_WORDS[@]} - 1)); COMPREPLY=()
  local fn
  fn=$(complete -p "$1" | sed -n 's/.*-F \([^ ]*\) .*/\1/p')
  "$fn" "$1" "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD-1]}"
  local got="${COMPREPLY[*]}"
  [ "$got" = "$want" ] || fail "'$*': got '$got', want '$want'"
}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir "$scratch/logdir"; : >"$scratch/model.bin"
expect "goal" corvidctl go
expect "hold_distance" corvidctl goal ho
expect "explore" corvidctl --socket /tmp/s mode ex
expect "info rollback load" corvidctl model ""
expect "$scratch/model.bin" corvidctl model load "$scratch/mo"
expect "motor_driver" corvidctl fault mo
expect "stuck" corvidctl fault sonar stu
expect "set-address" srf02-tool --bus /dev/i2c-3 se
expect "--count" srf02-tool read --c
expect "fit" corvid-train f
expect "direction mse" corvid-train fit --criterion ""
expect "--hold-out-newest" corvid-train fit --hold
expect "$scratch/logdir" corvid-train fit --log "$scratch/lo"
expect "export" corvid-log ex
expect "--csv" corvid-log export "$scratch/logdir" --cs
expect "$scratch/logdir" corvid-log summary "$scratch/lo"
expect "--out --model" corvid-log plot "$scratch/logdir" --
[ "$status" -ne 0 ] || echo "completion test: 17 completions of 4 programs: ok"
exit "$status"
