"""Talking to a running corvidd from the scripts: one control-socket request,
and the daemon's memory from /proc. Used by scripts/soak,
bench/daemon_load.py and bench/ensemble_memory.py."""
import json
import socket
import time


def ask(path, request, timeout=5.0):
    """One request on the control socket; raises OSError or ValueError."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(timeout)
        s.connect(path)
        s.sendall((json.dumps(request) + "\n").encode())
        data = b""
        while not data.endswith(b"\n"):
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    return json.loads(data)


def proc_kib(pid, key="VmRSS"):
    """A kB field of /proc/PID/status (VmRSS, VmLck, ...), None once it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def wait_for_socket(path, timeout=30):
    """True once the daemon answers a status request, False after `timeout` s."""
    until = time.monotonic() + timeout
    while time.monotonic() < until:
        try:
            if ask(path, {"request": "status"}).get("ok"):
                return True
        except OSError:
            pass
        time.sleep(0.1)
    return False
