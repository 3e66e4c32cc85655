#!/usr/bin/env python3
"""The host's end of a Sabertooth wire: what a guest wrote to its serial port.

  sabertooth_wire.py record SOCKET OUT
      Connects to SOCKET (a qemu chardev server, retried for 60 s) and
      appends each chunk it reads to OUT as "<host CLOCK_REALTIME ns> <hex>".
  sabertooth_wire.py moving OUT SINCE_NS
      Exit 0 when a packet commanding a track to move came after SINCE_NS.
  sabertooth_wire.py marker OUT SINCE_NS
      Prints when the first marker byte (0xFF, never part of a packet) came
      after SINCE_NS: the guest writes one just before it kills corvidd, so
      the kill is timed on the host's clock, not across two clocks.
  sabertooth_wire.py stopped OUT FROM_NS UNTIL_NS
      Prints, as JSON, the first time at or after FROM_NS from which every
      motor packet up to UNTIL_NS commands zero (ms after FROM_NS), and
      whether a track was commanded to move in the 2 s before FROM_NS
      or after it, before that stop (else there was nothing to stop).

Packetized serial (Dimension Engineering's 2x5 manual): address 128-135,
command, data, checksum = (address + command + data) & 0x7F. Commands 0/1
and 4/5 drive motor 1 and 2 forward/back, 8-11 mixed drive/turn, 14 the
serial timeout.
"""
import json
import socket
import sys
import time

MOTOR = {0: ("m1", 1), 1: ("m1", -1), 4: ("m2", 1), 5: ("m2", -1),
         8: ("drive", 1), 9: ("drive", -1), 10: ("turn", 1), 11: ("turn", -1)}


def record(path, out):
    deadline = time.monotonic() + 60
    while True:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            s.connect(path)
            break
        except OSError:
            s.close()
            if time.monotonic() > deadline:
                sys.exit(f"sabertooth_wire: cannot connect to {path}")
            time.sleep(0.2)
    with open(out, "a", buffering=1) as f:
        while True:
            data = s.recv(4096)
            if not data:
                return
            f.write(f"{time.time_ns()} {data.hex()}\n")


def packets(out):
    """(ns, address, command, data) for each valid packet, in order."""
    pending = []  # (ns, byte)
    with open(out) as f:
        for line in f:
            ns, hexed = line.split()
            pending.extend((int(ns), b) for b in bytes.fromhex(hexed))
            while len(pending) >= 4:
                a, c, d, k = (b for _, b in pending[:4])
                if 128 <= a <= 135 and c < 128 and d < 128 and k == (a + c + d) & 0x7F:
                    yield pending[3][0], a, c, d
                    del pending[:4]
                else:
                    del pending[0]  # resynchronise on the next byte


def marker(out, since_ns):
    with open(out) as f:
        for line in f:
            ns, hexed = line.split()
            if int(ns) > since_ns and 0xFF in bytes.fromhex(hexed):
                return int(ns)
    return None


def moving(out, since_ns):
    return any(ns > since_ns and c in MOTOR and d > 0 for ns, _, c, d in packets(out))


def stopped(out, from_ns, until_ns):
    state = {}
    moving_before = False
    stop_ns = None
    for ns, _, c, d in packets(out):
        if c not in MOTOR or ns > until_ns:
            continue
        name, sign = MOTOR[c]
        state[name] = sign * d
        still = all(v == 0 for v in state.values())
        if not still and ns >= from_ns - 2_000_000_000:
            moving_before = True
        if ns < from_ns:
            continue
        if still and stop_ns is None:
            stop_ns = ns
        elif not still:
            stop_ns = None  # moved again: not stopped yet
    return {"stop_ms": None if stop_ns is None else (stop_ns - from_ns) / 1e6, "moving_before": moving_before}


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "record":
        record(sys.argv[2], sys.argv[3])
    elif mode == "moving":
        sys.exit(0 if moving(sys.argv[2], int(sys.argv[3])) else 1)
    elif mode == "marker":
        found = marker(sys.argv[2], int(sys.argv[3]))
        if found is None:
            sys.exit("sabertooth_wire: no marker on the wire")
        print(found)
    elif mode == "stopped":
        print(json.dumps(stopped(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))))
    else:
        sys.exit(__doc__)
