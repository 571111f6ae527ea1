#!/usr/bin/python3
"""The systemd notification protocol of pickvisiond on a real unix datagram socket that this
test owns (NOTIFY_SOCKET), with WATCHDOG_USEC set as systemd sets it for WatchdogSec=:

- READY=1 with a STATUS= line arrives once the daemon serves; STATUS= follows periodically;
- WATCHDOG=1 arrives periodically while scenes are triggered and computed;
- when a pipeline thread hangs (the replay camera's documented STALL file naming the left
  camera: its grab() does not return, as a driver stuck in the kernel would), the daemon logs
  which thread, and only that one, names it in STATUS=, and sends no WATCHDOG=1 at all while
  it hangs, so systemd would restart it;
- once the thread is back, pings and TRIGGERs work again; SIGTERM sends STOPPING=1.

The cell is a small one of its own (320x256, two scenes), so a scene computes in well under
the health window even on a loaded machine: a slow computation is not what is tested here."""
import os
import select
import signal
import socket
import subprocess
import time

from pvtest import *

PICKVISION = os.environ.get("PV_PICKVISION", "pickvision")
WATCHDOG_USEC = 1_000_000  # pings every 0.5 s; the daemon's health window is then 3 s


class Notifications:
    """The datagrams pickvisiond sends to NOTIFY_SOCKET, in order of arrival."""

    def __init__(self, path):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        self.sock.bind(path)
        self.seen = []

    def poll(self, timeout):
        """Reads what arrives within `timeout` seconds (at least one datagram if any comes)."""
        r, _, _ = select.select([self.sock], [], [], timeout)
        got = []
        while r:
            got.append(self.sock.recv(65536).decode(errors="replace"))
            r, _, _ = select.select([self.sock], [], [], 0)
        self.seen += got
        return got

    def wait_for(self, pred, timeout, what):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for m in self.poll(min(0.2, max(0.0, deadline - time.monotonic()))):
                if pred(m):
                    return m
        fail(f"no notification {what} within {timeout} s; got: {self.seen[-10:]}")

    def drain(self):
        return self.poll(0)


def fields(msg):
    return dict(l.split("=", 1) for l in msg.split("\n") if "=" in l)


wd = workdir("watchdog")
cell = os.path.join(wd, "cell")
sim = subprocess.run([PICKVISION, "simulate", "--out", cell, "--scenes", "2", "--seed", "4", "--width", "320"],
                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120)
check(sim.returncode == 0, "simulate failed: " + sim.stderr.decode(errors="replace"))
config = os.path.join(cell, "cell.yaml")
with open(config, "a") as f:
    f.write("\ndaemon:\n  snapshot_dir: " + os.path.join(wd, "snapshots") + "\n")

notify = Notifications(os.path.join(wd, "notify.sock"))
env = dict(os.environ, NOTIFY_SOCKET=os.path.join(wd, "notify.sock"), WATCHDOG_USEC=str(WATCHDOG_USEC))
env.pop("WATCHDOG_PID", None)
proc = subprocess.Popen([DAEMON, "--config", config, "--replay", cell, "--tcp-port", "0", "--modbus-port", "0",
                         "--http-port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
daemon = Peer.__new__(Peer)  # the helpers of Peer on a process started with our environment
daemon.what, daemon.proc = "pickvisiond", proc
stall = os.path.join(cell, "STALL")
try:
    daemon.ports = read_json_line(proc, "pickvisiond", 60)

    # READY=1 comes with the first STATUS= line.
    ready = notify.wait_for(lambda m: "READY=1" in m.split("\n"), 30, "READY=1")
    check("STATUS" in fields(ready) and "job default" in fields(ready)["STATUS"], "READY=1 without STATUS=: " + ready)

    # Progress: scenes are triggered and computed while WATCHDOG=1 keeps arriving.
    robot = Robot(daemon.ports["tcp"])
    pings = 0
    for k in range(4):
        t = robot.ask("TRIGGER")
        check(t.startswith("OK,"), "TRIGGER failed: " + t)
        got, objs = parse_all(robot.ask("GET_ALL,60000"))
        check(got == int(t.split(",")[1]), "GET_ALL answered another scene")
        pings += sum(m == "WATCHDOG=1" for m in notify.drain())
    deadline = time.monotonic() + 30
    while pings < 3 and time.monotonic() < deadline:
        pings += sum(m == "WATCHDOG=1" for m in notify.poll(0.5))
    check(pings >= 3, f"only {pings} WATCHDOG=1 while the pipeline ran")
    notify.wait_for(lambda m: m.startswith("STATUS=") and " ok" in m, 10, "STATUS= (periodic)")

    # Stall: the left camera's grab hangs; the TRIGGER fails with CAMERA after its frame
    # timeout, and the stuck acquisition thread stops the pings.
    with open(stall, "w") as f:
        f.write("left\n")
    t = robot.ask("TRIGGER")
    check(t.startswith("ERR,") and ",CAMERA," in t, "TRIGGER with a hung camera: " + t)
    line = wait_stderr(daemon, "no watchdog ping", 30)
    check("pv-acq-left" in line and "pv-acq-right" not in line, "the log names the hung thread only: " + line)
    # Every ping sent before the daemon noticed is already queued on the socket: drop them.
    notify.drain()
    status = notify.wait_for(lambda m: m.startswith("STATUS=") and "stalled: " in m, 10,
                             "STATUS= naming the stalled thread")
    check(status.endswith("stalled: pv-acq-left"), "STATUS= names the hung thread only: " + status)
    # While the thread hangs, three more ping periods (and a STATUS= period) bring no ping.
    quiet_until = time.monotonic() + 3 * WATCHDOG_USEC / 2e6 + 2.5
    while time.monotonic() < quiet_until:
        for m in notify.poll(quiet_until - time.monotonic()):
            check(m != "WATCHDOG=1", "WATCHDOG=1 while a pipeline thread hangs")
    check(os.path.exists(stall), "the stall lasted the whole quiet period")

    # Recovery: the grab returns, the thread is back, pings and scenes resume.
    os.remove(stall)
    notify.wait_for(lambda m: m == "WATCHDOG=1", 30, "WATCHDOG=1 after the thread came back")
    wait_stderr(daemon, "watchdog pings again", 10)
    t = robot.ask("TRIGGER")
    check(t.startswith("OK,"), "TRIGGER after the stall: " + t)
    got, objs = parse_all(robot.ask("GET_ALL,60000"))
    check(got == int(t.split(",")[1]), "GET_ALL after the stall answered another scene")
    robot.close()

    rc = daemon.stop()
    check(rc == 0, f"pickvisiond exited {rc} after SIGTERM")
    notify.wait_for(lambda m: "STOPPING=1" in m.split("\n"), 5, "STOPPING=1")
finally:
    if os.path.exists(stall):
        os.remove(stall)
    daemon.kill()
    cleanup(wd)
print("ok: READY=1, STATUS=, periodic WATCHDOG=1, no ping while a pipeline thread hung, STOPPING=1")
