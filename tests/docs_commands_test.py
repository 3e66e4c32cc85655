#!/usr/bin/env python3
"""Every command in the command blocks of README.md and docs/ (issue 40):
run here as written against the simulated robot, or named in NOT_HERE with
why a build machine cannot run it. A command neither table knows fails the
test, so a new example is either run or its reason is written down.

What "as written" allows is all in TRANSLATE: the build directory under
test for build/host, the docs' robot paths mapped to this test's files,
and corvidctl given the test daemon's socket (on the robot the default is
right). Usage notation (a|b, [a|b], "pause / resume") stands for each
command it names, and each of them is run. A command that would run for
minutes gets SHORTEN's options added, each with its reason; every option
the doc wrote is still parsed and used.

Usage: docs_commands_test.py SOURCE_DIR BUILD_DIR WORK_DIR
"""
import json
import os
import pathlib
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time

root = pathlib.Path(sys.argv[1]).resolve()
build = pathlib.Path(sys.argv[2]).resolve()
work = pathlib.Path(sys.argv[3]).resolve()

# Commands that cannot run on a build machine, by a pattern on the command
# as written, with the reason and where else it is tested.
NOT_HERE = [
    (r"^(ssh|scp|sudoedit|sudo) ", "on the robot, over SSH"),
    (r"^scripts/(package|deploy)\b", "a clean cross build and a robot; deploy_test runs deploy against a loopback sshd"),
    (r"^scripts/pull-log\b", "a robot over SSH; workstation_test runs pull-log against a loopback sshd"),
    (r"^scripts/test\b", "the whole suite, of which this test is part"),
    (r"^scripts/(bootstrap|make-sysroot)\b", "installs packages as root (scripts/test runs both first)"),
    (r"^cmake ", "the build this test runs in"),
    (r"^ctest ", "the suite this test is part of"),
    (r"^scripts/bench\b", "minutes on an otherwise idle machine; bench_smoke runs the suite once"),
    (r"^scripts/run-sim\b", "builds corvid-sim with cmake first; the corvid-sim experiment commands below run here"),
    (r"^scripts/(fuzz|soak)\b", "minutes each; scripts/test runs every fuzzer for 10 s"),
    (r"^scripts/sweep\b", "several experiments; sweep_test runs scripts/sweep"),
    (r"^scripts/run-shards\b", "GNU parallel over SSH; shards_test runs it on loopback"),
    (r"^printf .*> hosts$", "the run-shards example's host file"),
    (r"^#SBATCH", "a Slurm batch script: a cluster"),
    (r"^scripts/robot-vm\b|^opts=\(\)", "boots the emulated robot (minutes); robot_vm_test runs it"),
    (r"^srf02-tool ", "sonars on a real I2C bus; test_srf02_tool runs it against the fake bus"),
    (r"^(unzstd|gdb-multiarch) |^mkdir sysroot$|^cp -a build/sysroot-armhf/|^dpkg-deb -x", "a core dump from the robot"),
    (r"^scripts/plot-experiment results --seed 2", "seed 2's results; plot_paths_test runs plot-experiment"),
    (r"^corvidctl drive$", "keys from a terminal; test_daemon_manual drives it with --keys"),
    (r"^corvidctl model load FILE", "FILE is the reader's; workstation_test offers models to the gate"),
]

# Options added to commands that would otherwise run for minutes.
SHORTEN = [
    (r"^corvid-sim experiment .*--compare", ["--quick", "--jobs", "2"], "short evaluations (--quick)"),
    (r"^corvid-sim experiment ", ["--quick", "--no-oracle", "--first-seed", "1"], "short evaluations (--quick)"),
    (r"^corvid-train fit ", ["--max-iterations", "60"], "60 RPROP iterations a training"),
    (r"^corvidctl (--socket \S+ )?dashboard", ["--listen", "127.0.0.1:0"], "any free port: another test may hold 8080"),
]
# Commands whose answer on a robot that has just started is a refusal: the
# status and the words the doc's reader will see.
REFUSED = [
    (r"^corvidctl model rollback$", 1, "no previous model to roll back to"),
]
# Replacements inside a command, for the same reason.
FEWER = [("--seeds 10", "--seeds 1"), ("--seeds 3", "--seeds 1"), ("--homing 5", "--homing 1"),
         ("--restarts 10", "--restarts 1")]

state = work / "state"
robot_log = work / "robot" / "experience"
socket = state / "control.sock"
TRANSLATE = [
    ("build/host/", f"{build}/"),
    ("/tmp/corvid", str(state)),
    ("/etc/corvid/corvid.toml", str(root / "config/corvid.toml")),
    ("/var/lib/corvid/experience", str(robot_log)),
    ("logs/robot", str(robot_log)),
    (" DIR", f" {robot_log}"),
]
tools = {"corvidd": "src/daemon", "corvidctl": "src/corvidctl", "corvid-sim": "src/sim", "corvid-train": "src/tools",
         "corvid-log": "src/tools"}
os.environ["PATH"] = ":".join([str(build / d) for d in sorted(set(tools.values()))] + [os.environ["PATH"]])

failures = []
ran = skipped = 0


def command_units(doc):
    """(line, command) for each command of each fenced block."""
    fenced, block = False, []
    for number, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
        if line.lstrip().startswith("```"):
            if fenced:
                yield from block_commands(block)
            fenced, block = not fenced, []
            continue
        if fenced:
            block.append((number, line))


def strip_comment(line):
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


def block_commands(block):
    if block and block[0][1].startswith("#!"):
        yield block[0][0], "#SBATCH " + block[0][1]
        return
    pending, first, heredoc = "", 0, None
    for number, line in block:
        if heredoc:
            pending += "\n" + line
            if line.strip() == heredoc:
                yield first, pending
                pending, first, heredoc = "", 0, None
            continue
        text = strip_comment(line)
        if not text.strip():
            continue
        first = first or number
        if text.endswith("\\"):
            pending += text[:-1].strip() + " "
            continue
        full, pending = pending + text.strip(), ""
        marker = re.search(r"<<'?(\w+)'?", full)
        if marker:
            pending, heredoc = full, marker.group(1)
            continue
        for part in full.split(" && "):
            yield first, part.strip()
        first = 0


def expand(words):
    """Usage notation to the commands it stands for."""
    if "/" in words:
        i = words.index("/")
        return expand(words[:i]) + expand(words[:i - 1] + words[i + 1:])
    for i, w in enumerate(words):
        optional = w.startswith("[") and w.endswith("]")
        core = w[1:-1] if optional else w
        if "|" in core:
            rest = [words[:i] + [alt] + words[i + 1:] for alt in core.split("|")]
            out = [c for r in rest for c in expand(r)]
            return ([words[:i] + words[i + 1:]] if optional else []) + out
    return [words]


daemon = {"process": None}


def daemon_alive():
    p = daemon["process"]
    return p is not None and p.poll() is None


def wait_for_daemon(deadline_s=30.0):
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        if not daemon_alive():
            return False
        if subprocess.run(["corvidctl", "--socket", str(socket), "status"], capture_output=True).returncode == 0:
            return True
        time.sleep(0.1)
    return False


def start_daemon(words, where):
    stop_daemon()
    state.mkdir(parents=True, exist_ok=True)
    log = open(work / "corvidd.log", "a")
    daemon["process"] = subprocess.Popen(words, cwd=work, stdout=log, stderr=subprocess.STDOUT)
    daemon["words"] = words
    if not wait_for_daemon():
        failures.append(f"{where}: corvidd did not answer on {socket} (see {work}/corvidd.log)")


def stop_daemon():
    p = daemon["process"]
    if p is not None and p.poll() is None:
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
    daemon["process"] = None


def translate(text):
    for old, new in TRANSLATE + FEWER:
        text = text.replace(old, new)
    return text


def run(where, written):
    global ran
    background = written.endswith(" &")
    text = translate(written[:-2] if background else written)
    words = shlex.split(text)
    name = os.path.basename(words[0])
    words[0] = str(build / tools[name] / name)
    for pattern, extra, _ in SHORTEN:
        if re.search(pattern, bare(written)):
            words += extra
            break
    if name == "corvidctl" and "--socket" not in words:
        words[1:1] = ["--socket", str(socket)]
    ran += 1
    if background:
        start_daemon(words, where)
        return
    if name == "corvidctl" and not daemon_alive():
        start_daemon(daemon.get("words") or canonical_daemon(), where)
    interactive = name == "corvidctl" and ("watch" in words or "dashboard" in words)
    if interactive:
        # Until it has shown what it is for, then Ctrl-C as a person leaves.
        wanted = "#token=" if "dashboard" in words else "motors forward"
        shown = work / "interactive.out"
        with open(shown, "w") as out:
            p = subprocess.Popen(words, cwd=work, stdout=out, stderr=subprocess.STDOUT)
            end = time.monotonic() + 15
            while p.poll() is None and wanted not in shown.read_text() and time.monotonic() < end:
                time.sleep(0.05)
            alive = p.poll() is None
            p.send_signal(signal.SIGINT)
            p.wait(timeout=10)
        text = shown.read_text()
        if not alive or wanted not in text:
            failures.append(f"{where}: {written}: {'left' if not alive else 'ran'} without showing {wanted!r} "
                            f"(exit {p.returncode}): {text[-400:]}")
        return
    r = subprocess.run(words, cwd=work, capture_output=True, text=True, timeout=600)
    refusal = next(((code, text) for pattern, code, text in REFUSED if re.search(pattern, bare(written))), None)
    if refusal:
        if r.returncode != refusal[0] or refusal[1] not in r.stdout + r.stderr:
            failures.append(f"{where}: {written}: exit {r.returncode}, not the refusal {refusal}: "
                            f"{(r.stdout + r.stderr)[-400:]}")
        return
    if r.returncode != 0:
        failures.append(f"{where}: {written}: exit {r.returncode}: {(r.stdout + r.stderr)[-600:]}")
        return
    if "--json" in words:
        try:
            json.loads(r.stdout)
        except ValueError:
            failures.append(f"{where}: {written}: not JSON: {r.stdout[:200]}")
    for i, w in enumerate(words[:-1]):
        if w == "--out" and words[i + 1].endswith(".png") and not (work / words[i + 1]).read_bytes().startswith(
                b"\x89PNG"):
            failures.append(f"{where}: {written}: {words[i + 1]} is not a PNG")
    if name == "corvidctl" and words[3:5] == ["fault", "trainer"] and words[5:6] == ["crash"]:
        # The docs say corvidd exits 1 with its tracks stopped.
        try:
            code = daemon["process"].wait(timeout=30)
        except subprocess.TimeoutExpired:
            code = None
        if code != 1:
            failures.append(f"{where}: {written}: corvidd's exit status {code}, the docs say 1")
        daemon["process"] = None


def bare(command):
    """The command with build/host's directory left off its program."""
    return re.sub(r"^build/host/src/\w+/", "", command)


def canonical_daemon():
    for doc in docs:
        for _, command in command_units(doc):
            if command.startswith("build/host/src/daemon/corvidd ") and command.endswith(" &"):
                words = shlex.split(translate(command[:-2]))
                words[0] = str(build / "src/daemon/corvidd")
                return words
    raise SystemExit("no corvidd command in the docs to run the others against")


shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)
# The docs' paths relative to the repository.
for top in ("worlds", "config", "scripts"):
    (work / top).symlink_to(root / top)
# The robot's experience log that the workstation's commands read.
subprocess.run([str(build / "src/daemon/corvidd"), "--config", str(root / "config/corvid.toml"), "--sim",
                str(root / "worlds/thesis-arena.toml"), "--time-scale", "max", "--arm", "--max-steps", "1500",
                "--state-dir", str(work / "robot"), "--socket", str(work / "robot/control.sock")],
               check=True, capture_output=True)

docs = [root / "README.md"] + sorted((root / "docs").glob("*.md"))
try:
    for doc in docs:
        for number, command in command_units(doc):
            where = f"{doc.relative_to(root)}:{number}"
            reason = next((why for pattern, why in NOT_HERE if re.search(pattern, bare(command))), None)
            if reason:
                skipped += 1
                print(f"{where}: not here ({reason}): {command}")
                continue
            if shlex.split(bare(command))[0] not in tools:
                failures.append(f"{where}: neither run nor named in NOT_HERE: {command}")
                continue
            background = command.endswith(" &")
            for words in expand(shlex.split(command[:-2] if background else command)):
                written = shlex.join(words) + (" &" if background else "")
                print(f"{where}: {written}", flush=True)
                run(where, written)
finally:
    stop_daemon()

print(f"docs commands: {ran} run, {skipped} not here, {len(failures)} failed")
for f in failures:
    print("FAILED:", f)
sys.exit(1 if failures or ran == 0 else 0)
