# Sourced by the tests that need an SSH server: a throwaway sshd on a spare
# port of the loopback addresses given (default 127.0.0.1), with its own
# host key and a throwaway user key. Needs $work (a scratch directory) and
# fail(); sets $port, $sshd_pid and $work/user_key. The caller kills
# $sshd_pid on exit.
# With LOOPBACK_SSHD_SHELL=/bin/dash (root only), the logged-in user's
# shell, the one that runs every remote command, is that one: sshd alone
# sees a copy of /etc/passwd that says so, bind-mounted in a mount
# namespace of its own, and the machine's own file is not touched.
start_loopback_sshd() {
  [ -x /usr/sbin/sshd ] || fail "openssh-server is not installed (scripts/bootstrap installs it)"
  local addresses=("$@")
  [ ${#addresses[@]} -gt 0 ] || addresses=(127.0.0.1)
  ssh-keygen -q -t ed25519 -N '' -f "$work/host_key"
  ssh-keygen -q -t ed25519 -N '' -f "$work/user_key"
  cp "$work/user_key.pub" "$work/authorized_keys"
  chmod 600 "$work/authorized_keys"
  local launch=()
  if [ -n "${LOOPBACK_SSHD_SHELL:-}" ]; then
    [ "$(id -u)" -eq 0 ] || fail "LOOPBACK_SSHD_SHELL needs root (a mount namespace for sshd's /etc/passwd)"
    [ -x "$LOOPBACK_SSHD_SHELL" ] || fail "$LOOPBACK_SSHD_SHELL is not installed"
    awk -F: -v OFS=: -v user="$(id -un)" -v shell="$LOOPBACK_SSHD_SHELL" '$1 == user { $7 = shell } 1' \
      /etc/passwd >"$work/passwd"
    launch=(unshare --mount --propagation private sh -c 'mount --bind "$0" /etc/passwd && exec "$@"' "$work/passwd")
  fi
  mkdir -p /run/sshd
  # A port found free may be taken before sshd binds it: sshd then exits
  # at once, and another port is tried.
  local attempt a up
  for attempt in 1 2 3; do
    port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
    {
      for a in "${addresses[@]}"; do echo "ListenAddress $a"; done
      cat <<CONF
Port $port
HostKey $work/host_key
AuthorizedKeysFile $work/authorized_keys
PidFile $work/sshd.pid
PermitRootLogin prohibit-password
PasswordAuthentication no
KbdInteractiveAuthentication no
UsePAM no
StrictModes no
Subsystem sftp internal-sftp
CONF
    } >"$work/sshd_config"
    "${launch[@]}" /usr/sbin/sshd -D -e -f "$work/sshd_config" 2>"$work/sshd.log" &
    sshd_pid=$!
    up=1
    for a in "${addresses[@]}"; do
      local deadline=$((SECONDS + 10))
      until python3 -c "import socket; socket.create_connection(('$a', $port), 0.2)" 2>/dev/null; do
        if ! kill -0 "$sshd_pid" 2>/dev/null || [ "$SECONDS" -ge "$deadline" ]; then
          up=0
          break
        fi
        sleep 0.1
      done
      [ "$up" -eq 1 ] || break
    done
    [ "$up" -eq 0 ] || return 0
    kill "$sshd_pid" 2>/dev/null || true
    wait "$sshd_pid" 2>/dev/null || true
  done
  fail "the loopback sshd did not come up on port $port: $(tail -3 "$work/sshd.log")"
}
