"""Shared helpers of the daemon's black-box tests: the real pickvisiond binary, real peers
(pymodbus, mbpoll), real sockets on 127.0.0.1. Every wait is bounded; nothing sleeps for
timing. Paths come from the environment CTest sets (PV_DAEMON, PV_CELL_DIR, ...)."""
import json
import os
import re
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

DAEMON = os.environ.get("PV_DAEMON", "pickvisiond")
CELL_DIR = os.environ.get("PV_CELL_DIR", "")
PYTHON = os.environ.get("PV_PYTHON", "/usr/bin/python3")
HERE = os.path.dirname(os.path.abspath(__file__))


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def read_json_line(proc, what, timeout=60):
    """The first stdout line of `proc` as JSON, waiting at most `timeout` seconds."""
    deadline = time.monotonic() + timeout
    buf = b""
    while time.monotonic() < deadline:
        r, _, _ = select.select([proc.stdout], [], [], 0.2)
        if r:
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            buf += chunk
            if b"\n" in buf:
                return json.loads(buf.split(b"\n", 1)[0])
        if proc.poll() is not None:
            break
    err = proc.stderr.read().decode(errors="replace") if proc.poll() is not None else ""
    fail(f"{what} printed no JSON line within {timeout} s (exit {proc.poll()}): {err[-2000:]}")


class Peer:
    """A child process that prints its port(s) as a JSON line and is stopped with SIGTERM."""

    def __init__(self, argv, what, timeout=60):
        self.what = what
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.ports = read_json_line(self.proc, what, timeout)

    def stop(self, timeout=30):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                fail(f"{self.what} did not stop within {timeout} s of SIGTERM")
        return self.proc.returncode

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def stderr_text(self):
        return self.proc.stderr.read().decode(errors="replace") if self.proc.poll() is not None else ""


def start_pymodbus(port=0):
    return Peer([PYTHON, os.path.join(HERE, "pymodbus_io.py"), "--port", str(port)], "pymodbus I/O module", 30)


def write_config(workdir, extra="", projector_port=None, daemon_extra=""):
    """The simulated cell's config with absolute paths, plus our daemon/projector sections."""
    check(CELL_DIR and os.path.isfile(os.path.join(CELL_DIR, "cell.yaml")), f"no simulated cell in '{CELL_DIR}'")
    text = open(os.path.join(CELL_DIR, "cell.yaml")).read()
    text = re.sub(r"^calibration:.*$", "calibration: " + os.path.join(CELL_DIR, "stereo.yaml"), text, flags=re.M)
    text += "\ndaemon:\n  snapshot_dir: " + os.path.join(workdir, "snapshots") + "\n" + daemon_extra
    if projector_port is not None:
        text += f"projector:\n  modbus: \"127.0.0.1:{projector_port}\"\n  coil: 2\n  timeout_ms: 300\n" \
                f"  reconnect_min_ms: 50\n  reconnect_max_ms: 200\n  settle_on_ms: 5\n  settle_off_ms: 5\n"
    text += extra
    path = os.path.join(workdir, "cell.yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def start_daemon(config, replay=True, extra_args=()):
    argv = [DAEMON, "--config", config, "--tcp-port", "0", "--modbus-port", "0", "--http-port", "0"]
    if replay:
        argv += ["--replay", CELL_DIR]
    return Peer(argv + list(extra_args), "pickvisiond", 60)


def scenes():
    return sorted(d for d in os.listdir(CELL_DIR) if os.path.isfile(os.path.join(CELL_DIR, d, "left.png")))


def truth(scene):
    with open(os.path.join(CELL_DIR, scene, "truth.json")) as f:
        return json.load(f)["objects"]


class Robot:
    """A robot program's view of the TCP protocol: one line out, one line back."""

    def __init__(self, port, timeout=60):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout)
        self.buf = b""

    def send_raw(self, data):
        self.sock.sendall(data)

    def line(self):
        while b"\r\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                fail("the daemon closed the connection; pending: %r" % self.buf)
            self.buf += chunk
        out, self.buf = self.buf.split(b"\r\n", 1)
        return out.decode()

    def ask(self, cmd):
        self.send_raw(cmd.encode() + b"\n")
        return self.line()

    def close(self):
        self.sock.close()


def parse_all(reply):
    """OK,<scene>,<n>,(model,x,y,z,rz,score)* -> (scene id, [objects])."""
    f = reply.split(",")
    check(f[0] == "OK", "GET_ALL failed: " + reply)
    n = int(f[2])
    check(len(f) == 3 + 6 * n, "GET_ALL has %d fields for %d objects: %s" % (len(f), n, reply))
    objs = [dict(model=f[3 + 6 * i], x=float(f[4 + 6 * i]), y=float(f[5 + 6 * i]), z=float(f[6 + 6 * i]),
                 rz=float(f[7 + 6 * i]), score=float(f[8 + 6 * i])) for i in range(n)]
    return int(f[1]), objs


def matches(detected, truth_objects, tol_mm=25.0):
    """How many detections lie within tol_mm of a truth object (x, y and z)."""
    n = 0
    for d in detected:
        if any(abs(d["x"] - t["x"]) < tol_mm and abs(d["y"] - t["y"]) < tol_mm and abs(d["z"] - t["z"]) < tol_mm
               for t in truth_objects):
            n += 1
    return n


def wait_until(pred, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = pred()
        if v:
            return v
        time.sleep(0.05)  # polling a peer's state, bounded by the deadline
    fail(f"{what} did not happen within {timeout} s")


def workdir(name):
    d = tempfile.mkdtemp(prefix="pv_" + name + "_")
    return d


def cleanup(d):
    shutil.rmtree(d, ignore_errors=True)


def wait_stderr(peer, text, timeout):
    """Reads the peer's stderr until a line holds `text` (bounded); returns that line."""
    deadline = time.monotonic() + timeout
    buf = getattr(peer, "_err", b"")
    while time.monotonic() < deadline:
        lines = buf.split(b"\n")
        for i, l in enumerate(lines[:-1]):
            if text.encode() in l:
                peer._err = b"\n".join(lines[i + 1:])
                return l.decode(errors="replace")
        r, _, _ = select.select([peer.proc.stderr], [], [], 0.2)
        if r:
            chunk = os.read(peer.proc.stderr.fileno(), 65536)
            if not chunk:
                break
            buf += chunk
    peer._err = buf
    fail(f"{peer.what} did not log '{text}' within {timeout} s")
