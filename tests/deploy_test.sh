#!/usr/bin/env bash
# End-to-end test of scripts/deploy against a real sshd on 127.0.0.1, with a
# throwaway key, installing the amd64 package into a target root directory
# (the machine's own system is not touched).
# Usage: tests/deploy_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d "$build/deploy-test.XXXXXX")
sshd_pid=""
cleanup() {
  [ -z "$sshd_pid" ] || kill "$sshd_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "deploy test: FAILED: $*" >&2; exit 1; }
# dpkg -i on the loopback robot needs ldconfig and start-stop-daemon, which
# only root's PATH holds, and the dash login below a mount namespace.
[ "$(id -u)" -eq 0 ] || fail "needs root: deploy's dpkg -i on the loopback robot, and sshd's own passwd"

# The package, from this build.
cpack --config "$build/CPackConfig.cmake" -B "$work/pkg" >/dev/null
deb=$(ls "$work"/pkg/corvid_*_amd64.deb)

# A throwaway sshd on a spare loopback port. Its remote shell is dash, as
# on a Debian robot whose root logs in to sh: nothing deploy sends may lean
# on bash's quoting (sshd's passwd of its own: root, above).
. "$src/tests/loopback_sshd.sh"
export LOOPBACK_SSHD_SHELL=/bin/dash
start_loopback_sshd 127.0.0.1

# One list of ssh options: deploy's --ssh-option pairs and plain ssh's -o.
ssh_options=("Port=$port" "IdentityFile=$work/user_key" "User=$(id -un)"
             "UserKnownHostsFile=$work/known_hosts" "StrictHostKeyChecking=accept-new")
opts=() ssh_o=()
for o in "${ssh_options[@]}"; do opts+=(--ssh-option "$o"); ssh_o+=(-o "$o"); done
shell=$(ssh -o BatchMode=yes "${ssh_o[@]}" 127.0.0.1 'readlink /proc/$$/exe')
case "$shell" in
  */dash) echo "deploy test: the remote shell is $shell" ;;
  *) fail "the remote shell is $shell, not dash" ;;
esac
deploy() { "$src/scripts/deploy" 127.0.0.1 "${opts[@]}" "$@"; }
target=$work/target

# What the host's own /etc/corvid holds (files and their hashes, or absent):
# an install into a target root must leave it exactly as it was.
etc_state() {
  if [ -e /etc/corvid ]; then find /etc/corvid -exec stat -c '%n %F %s %Y' {} + | sort; else echo absent; fi
}
etc_before=$(etc_state)

# 1. A real install into the target root, with a checked configuration.
deploy --package "$deb" --root "$target" --config "$src/config/corvid.toml" >"$work/out" 2>&1 ||
  { cat "$work/out"; fail "deploy did not succeed"; }
[ -x "$target/usr/bin/corvidd" ] || fail "corvidd not installed in the target root"
[ -f "$target/lib/systemd/system/corvid.service" ] || [ -f "$target/usr/lib/systemd/system/corvid.service" ] ||
  fail "unit not installed"
cmp -s "$src/config/corvid.toml" "$target/etc/corvid/corvid.toml" || fail "configuration not installed"
grep -q "configuration checked and installed" "$work/out" || fail "no word of the configuration check"
[ "$(etc_state)" = "$etc_before" ] || fail "the host's /etc/corvid changed"
echo "deploy test: install into a target root: ok"

# 2. An invalid configuration: refused on the robot, nothing replaced or installed.
sed 's/^epsilon = 0.0$/epsilom = 0.0/' "$src/config/corvid.toml" >"$work/typo.toml"
before=$(sha256sum <"$target/etc/corvid/corvid.toml")
if deploy --package "$deb" --root "$target" --config "$work/typo.toml" >"$work/out" 2>&1; then
  fail "an invalid configuration was accepted"
fi
grep -q "is not valid on 127.0.0.1, nothing changed" "$work/out" || { cat "$work/out"; fail "no clear message for a bad configuration"; }
grep -q "controller.epsilom: unknown key" "$work/out" || { cat "$work/out"; fail "the message does not say what is wrong"; }
[ "$before" = "$(sha256sum <"$target/etc/corvid/corvid.toml")" ] || fail "the old configuration was replaced"
echo "deploy test: invalid configuration refused: ok"

# 3. The wrong architecture: refused before anything is copied.
dpkg-deb -R "$deb" "$work/repack"
sed -i 's/^Architecture: amd64/Architecture: armhf/' "$work/repack/DEBIAN/control"
dpkg-deb -b "$work/repack" "$work/corvid_armhf.deb" >/dev/null
if deploy --package "$work/corvid_armhf.deb" --root "$work/other" >"$work/out" 2>&1; then
  fail "an armhf package was installed on an amd64 host"
fi
grep -q "is amd64, the package is armhf: nothing changed" "$work/out" || { cat "$work/out"; fail "unclear arch error"; }
[ ! -e "$work/other" ] || fail "the wrong-architecture deploy changed the target"
echo "deploy test: wrong architecture refused: ok"

# 4. An unreachable host.
closed=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
if "$src/scripts/deploy" 127.0.0.1 --ssh-option "Port=$closed" --ssh-option "IdentityFile=$work/user_key" \
     --package "$deb" >"$work/out" 2>&1; then
  fail "deploy to a closed port succeeded"
fi
grep -q "cannot reach 127.0.0.1 over SSH" "$work/out" || { cat "$work/out"; fail "unclear unreachable error"; }
echo "deploy test: unreachable host refused: ok"

# 5. --dry-run changes nothing.
deploy --package "$deb" --root "$work/dry" --dry-run >"$work/out" 2>&1 || { cat "$work/out"; fail "dry run failed"; }
grep -q "would run on 127.0.0.1:" "$work/out" || fail "dry run printed no plan"
[ ! -e "$work/dry" ] || fail "dry run changed the target"
echo "deploy test: dry run: ok"
# 6. Names that a shell would expand: a target root and a configuration
#    file with spaces, quotes, a tab and $(...), and a model file with the same,
#    reach the robot as they are and run nothing there.
# (No slash inside the $(...): it would make the name a path.)
odd="$work/odd root 'q' \$(touch pwned-root)$(printf '\t')tab"
odd_config="$work/my \$(touch pwned-config) config.toml"
cp "$src/config/corvid.toml" "$odd_config"
deploy --package "$deb" --root "$odd" --config "$odd_config" >"$work/out" 2>&1 ||
  { cat "$work/out"; fail "deploy into a root with an odd name"; }
[ -x "$odd/usr/bin/corvidd" ] || fail "corvidd not installed in the oddly named root"
cmp -s "$src/config/corvid.toml" "$odd/etc/corvid/corvid.toml" || fail "configuration not installed under the odd root"
odd_model="$work/model \$(touch pwned-model) 'x'.bin"
printf 'not a model' >"$odd_model"
deploy --model "$odd_model" --dry-run >"$work/out" 2>&1 || { cat "$work/out"; fail "dry run of a model with an odd name"; }
grep -q "would run on 127.0.0.1: 'corvidctl' 'model' 'load' '/tmp/corvid-model\.[A-Za-z0-9]*/model.bin'" "$work/out" ||
  { cat "$work/out"; fail "the model was not copied under a fixed name"; }
# A shell that expanded one would have made the file in its working
# directory: the remote login's home, or here.
for f in pwned-root pwned-config pwned-model; do
  for d in "$HOME" "$PWD" "$work"; do
    [ ! -e "$d/$f" ] || fail "a name was expanded by a shell ($d/$f was made)"
  done
done
echo "deploy test: odd names reach the robot unexpanded: ok"

[ "$(etc_state)" = "$etc_before" ] || fail "the host's /etc/corvid changed"
echo "deploy test: all passed"
