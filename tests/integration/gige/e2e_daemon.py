#!/usr/bin/env python3
"""End to end: pickvisiond on two pickvision-gvsim cameras and the simulated I/O module gives
the same poses as pickvisiond on the replay back-end; a killed camera gives CAMERA errors and
a restarted one restores service without restarting the daemon.

Usage (inside run_in_netns.sh): e2e_daemon.py PICKVISION PICKVISIOND GVSIM WORKDIR
"""
import json
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import time

PICKVISION, PICKVISIOND, GVSIM, WORK = sys.argv[1:5]
SCENES = 3
DEADLINE_S = 60


class Proc:
    def __init__(self, argv, name):
        self.name = name
        self.p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=open(os.path.join(WORK, name + ".log"), "w"))

    def json_line(self, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            r, _, _ = select.select([self.p.stdout], [], [], max(0.0, end - time.monotonic()))
            if not r:
                break
            line = self.p.stdout.readline()
            if not line:
                break
            line = line.decode().strip()
            if line.startswith("{"):
                return json.loads(line)
        sys.exit(f"FAIL: {self.name} printed no ready line (see {WORK}/{self.name}.log)")

    def stop(self, sig=signal.SIGTERM):
        if self.p.poll() is None:
            self.p.send_signal(sig)
            try:
                self.p.wait(10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()


class Robot:
    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=30)
        self.buf = b""

    def ask(self, line):
        self.s.sendall(line.encode() + b"\n")
        while b"\r\n" not in self.buf:
            chunk = self.s.recv(4096)
            if not chunk:
                sys.exit("FAIL: the daemon closed the robot connection")
            self.buf += chunk
        reply, self.buf = self.buf.split(b"\r\n", 1)
        return reply.decode()


def run_scenes(robot, n):
    """TRIGGER then GET_ALL for n scenes; returns the poses of each scene."""
    poses = []
    for i in range(n):
        t = robot.ask("TRIGGER")
        if not t.startswith("OK,"):
            sys.exit(f"FAIL: scene {i}: TRIGGER -> {t}")
        g = robot.ask("GET_ALL,30000")
        f = g.split(",")
        if f[0] != "OK":
            sys.exit(f"FAIL: scene {i}: GET_ALL -> {g}")
        count = int(f[2])
        objs = [(f[3 + 6 * k], *map(float, f[4 + 6 * k:9 + 6 * k])) for k in range(count)]
        poses.append(objs)
    return poses


def daemon(config, extra, name):
    d = Proc([PICKVISIOND, "--config", config, "--tcp-port", "0", "--modbus-port", "0", "--http-port", "0"] + extra, name)
    ports = d.json_line(60)
    return d, Robot(ports["tcp"])


def gvsim(role, ip, io_port):
    g = Proc([GVSIM, "--scenes", sim, "--role", role, "--address", ip, "--io", f"127.0.0.1:{io_port}",
              "--unit", "1", "--coil", "0"], "gvsim-" + role)
    g.json_line(15)
    return g


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
sim = os.path.join(WORK, "sim")
subprocess.run([PICKVISION, "simulate", "--out", sim, "--scenes", str(SCENES), "--seed", "3"], check=True,
               stdout=subprocess.DEVNULL)
cell = os.path.join(sim, "cell.yaml")

# 1. replay back-end: the reference poses. The replay frames are stamped when grabbed, so on a
# loaded machine the pair tolerance must be as wide as for the simulated cameras below.
replay_cell = os.path.join(sim, "cell-replay.yaml")
with open(cell) as src, open(replay_cell, "w") as dst:
    dst.write(src.read())
    dst.write(f'\ncameras:\n  left: {{driver: replay, id: "{sim}"}}\n  right: {{driver: replay, id: "{sim}"}}\n'
              '  pair_tolerance_us: 500000\n')
d, robot = daemon(replay_cell, ["--replay", sim], "daemon-replay")
reference = run_scenes(robot, SCENES)
d.stop()
if not any(reference):
    sys.exit("FAIL: the replay run found no object at all; the comparison would prove nothing")

# 2. the same scenes through two GigE cameras and the projector I/O module
io = Proc([PICKVISION, "iosim", "--port", "0"], "iosim")
io_port = io.json_line(15)["port"]
left, right = gvsim("left", "127.0.1.1", io_port), gvsim("right", "127.0.1.2", io_port)
gige_cell = os.path.join(sim, "cell-gige.yaml")
with open(cell) as src, open(gige_cell, "w") as dst:
    dst.write(src.read())
    dst.write('\ncameras:\n'
              '  left: {driver: aravis, id: "127.0.1.1", frame_timeout_ms: 1000}\n'
              '  right: {driver: aravis, id: "127.0.1.2", frame_timeout_ms: 1000}\n'
              '  pair_tolerance_us: 500000\n'  # a loaded build machine; bench/gige measures the skew
              f'projector:\n  modbus: "127.0.0.1:{io_port}"\n  unit: 1\n  coil: 0\n')
d, robot = daemon(gige_cell, [], "daemon-gige")
live = run_scenes(robot, SCENES)
for i, (want, got) in enumerate(zip(reference, live)):
    if len(want) != len(got):
        sys.exit(f"FAIL: scene {i}: replay found {len(want)} objects, GigE {len(got)}: {want} vs {got}")
    for a, b in zip(want, got):
        if a[0] != b[0] or max(abs(x - y) for x, y in zip(a[1:], b[1:])) > 1e-3:
            sys.exit(f"FAIL: scene {i}: replay {a} vs GigE {b}")
print(f"poses agree on {SCENES} scenes ({sum(map(len, live))} objects)")

# 3. a camera goes away and comes back: CAMERA errors, then service without a daemon restart
left.stop(signal.SIGKILL)
t = robot.ask("TRIGGER")
if not t.startswith("ERR,") or "CAMERA" not in t:
    sys.exit(f"FAIL: TRIGGER with the left camera gone -> {t}")
left = gvsim("left", "127.0.1.1", io_port)
end = time.monotonic() + DEADLINE_S
while True:
    t = robot.ask("TRIGGER")
    if t.startswith("OK,"):
        break
    if time.monotonic() > end:
        sys.exit(f"FAIL: no service {DEADLINE_S} s after the camera came back; last TRIGGER -> {t}")
    time.sleep(0.5)  # the daemon reconnects with backoff; poll its answer
print("a killed camera gave CAMERA; after its restart TRIGGER works again")
d.stop()
for p in (left, right, io):
    p.stop()
print("PASS")
