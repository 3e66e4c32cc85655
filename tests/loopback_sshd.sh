# Sourced by the tests that need an SSH server: a throwaway sshd on a spare
# port of the loopback addresses given (default 127.0.0.1), with its own
# host key and a throwaway user key. Needs $work (a scratch directory) and
# fail(); sets $port, $sshd_pid and $work/user_key. The caller kills
# $sshd_pid on exit.
start_loopback_sshd() {
  [ -x /usr/sbin/sshd ] || fail "openssh-server is not installed (scripts/bootstrap installs it)"
  local addresses=("$@")
  [ ${#addresses[@]} -gt 0 ] || addresses=(127.0.0.1)
  ssh-keygen -q -t ed25519 -N '' -f "$work/host_key"
  ssh-keygen -q -t ed25519 -N '' -f "$work/user_key"
  cp "$work/user_key.pub" "$work/authorized_keys"
  chmod 600 "$work/authorized_keys"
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
  mkdir -p /run/sshd
  /usr/sbin/sshd -D -e -f "$work/sshd_config" 2>"$work/sshd.log" &
  sshd_pid=$!
  for a in "${addresses[@]}"; do
    for _ in $(seq 1 50); do
      python3 -c "import socket; socket.create_connection(('$a', $port), 0.2)" 2>/dev/null && break
      sleep 0.1
    done
  done
}
