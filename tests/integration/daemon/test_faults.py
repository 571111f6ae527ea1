#!/usr/bin/python3
"""Faults: the projector I/O module absent, appearing, killed mid-run and back; malformed,
oversized and binary lines; an idle client; 50 concurrent clients; SIGTERM with a client
waiting; bad config values. The daemon keeps serving, answers with the documented error,
and never answers a TRIGGER with another scene's poses."""
import random
import socket
import subprocess
import threading

from pvtest import *


def free_port():
    """A free TCP port below the ephemeral range, for the I/O module to take later. A port of
    that range can meanwhile become the source port of some connection (another test's, or
    the daemon's own attempts to reach the absent module, which can connect to themselves)."""
    with open("/proc/sys/net/ipv4/ip_local_port_range") as f:
        low = int(f.read().split()[0])
    for _ in range(100):
        p = random.randrange(max(1024, low - 12000), low)
        s = socket.socket()
        try:
            s.bind(("127.0.0.1", p))
            return p
        except OSError:
            continue
        finally:
            s.close()
    fail("no free port below the ephemeral range")


def expect_error(reply, name, what):
    f = reply.split(",")
    check(f[0] == "ERR" and len(f) >= 4 and f[2] == name, f"{what}: expected ERR,...,{name}, got {reply}")


def trigger_and_get(robot):
    t = robot.ask("TRIGGER")
    if not t.startswith("OK,"):
        return t, None
    sid = int(t.split(",")[1])
    reply = robot.ask("GET_ALL,60000")
    got, _ = parse_all(reply)
    check(got == sid, f"GET_ALL answered scene {got} after TRIGGER of {sid}: scenes mixed")
    return t, reply


wd = workdir("faults")

# --- bad configuration values: exit code 2, the message names the key and its line ---------
for body, key in (("daemon:\n  tcp_port: 70000\n", "daemon.tcp_port"),
                  ("daemon:\n  bogus_key: 1\n", "bogus_key"),
                  ("projector:\n  modbus: \"127.0.0.1:http\"\n", "projector.modbus"),
                  ("daemon:\n  float_word_order: XYZW\n", "daemon.float_word_order")):
    cfg = os.path.join(wd, "bad.yaml")
    good = open(write_config(wd)).read().split("\ndaemon:\n")[0]
    open(cfg, "w").write(good + "\n" + body)
    p = subprocess.run([DAEMON, "--config", cfg, "--replay", CELL_DIR, "--tcp-port", "0", "--modbus-port", "0",
                        "--http-port", "0"], capture_output=True, text=True, timeout=60)
    check(p.returncode == 2, f"bad config ({key}): exit code {p.returncode}, stderr {p.stderr[-300:]}")
    check(key in p.stderr and "line" in p.stderr, f"the message names {key} and its line: {p.stderr[-300:]}")
    check(p.stdout == "", "no ports line for a daemon that did not start")

# --- the I/O module is absent at start, then appears ------------------------------------------
port = free_port()
d = start_daemon(write_config(wd, projector_port=port))
r = Robot(d.ports["tcp"])
t, _ = trigger_and_get(r)
expect_error(t, "PROJECTOR", "TRIGGER without the I/O module")
expect_error(r.ask("GET,1000"), "PROJECTOR", "GET after a failed TRIGGER (never an older scene's poses)")
check(r.ask("STATUS").split(",")[1] == "ERROR", "STATUS after a projector failure")
io = start_pymodbus(port)
wait_until(lambda: trigger_and_get(r)[1] is not None, 60, "recovery once the I/O module is there")

# --- the module is killed mid-run, then comes back --------------------------------------------
io.kill()
t, _ = trigger_and_get(r)
expect_error(t, "PROJECTOR", "TRIGGER after the I/O module was killed")
io = start_pymodbus(port)
wait_until(lambda: trigger_and_get(r)[1] is not None, 60, "recovery once the I/O module is back")

# --- malformed, oversized and binary lines -----------------------------------------------------
expect_error(r.ask("x" * 300), "LINE_TOO_LONG", "a 300-byte line")
check(r.ask("PING") == "OK,PONG", "the connection works after an oversized line")
r.send_raw(b"\x00\xff\xfe\x01garbage\x7f\n")
bad = r.line()
check(bad.startswith("ERR,"), "binary line: " + bad)
expect_error(r.ask("GET,abc"), "BAD_ARGUMENT", "GET with a bad timeout")
expect_error(r.ask("FROBNICATE"), "UNKNOWN_COMMAND", "unknown command")
expect_error(r.ask("JOB,nosuchjob"), "JOB", "unknown job")
check(r.ask("PING") == "OK,PONG", "the connection works after malformed lines")

# --- 50 concurrent clients -------------------------------------------------------------------
errors = []


def client(i):
    try:
        c = Robot(d.ports["tcp"])
        if c.ask("PING") != "OK,PONG":
            errors.append(f"{i}: PING")
        if not c.ask("STATUS").startswith("OK,"):
            errors.append(f"{i}: STATUS")
        if not c.ask("GET_ALL,60000").startswith("OK,"):
            errors.append(f"{i}: GET_ALL")
        c.close()
    except Exception as e:  # noqa: BLE001 (any failure of a client counts)
        errors.append(f"{i}: {e}")


threads = [threading.Thread(target=client, args=(i,)) for i in range(50)]
for th in threads:
    th.start()
for th in threads:
    th.join(120)
check(not errors, "concurrent clients failed: %s" % errors[:5])
check(r.ask("PING") == "OK,PONG", "the daemon still serves after 50 clients")

# --- SIGTERM while a client waits for a scene: it gets a reply, the daemon exits 0 ----------
check(r.ask("TRIGGER").startswith("OK,"), "TRIGGER before SIGTERM")
r.send_raw(b"GET_ALL,60000\n")
d.proc.send_signal(15)
last = r.line()
check(last.startswith("OK,") or last.startswith("ERR,"), "the waiting client's reply: " + last)
check(d.stop() == 0, "exit code after SIGTERM")
io.stop()

# --- an idle client is closed by the idle timeout; others are served meanwhile -----------------
d2 = start_daemon(write_config(wd, daemon_extra="  idle_timeout_s: 1\n"))
idle = socket.create_connection(("127.0.0.1", d2.ports["tcp"]), timeout=30)
other = Robot(d2.ports["tcp"])
check(other.ask("PING") == "OK,PONG", "a client is served while another is idle")
closed = idle.recv(100)
check(closed == b"" or closed.startswith(b"ERR"), f"the idle client is closed: {closed!r}")
idle.close()
other.close()

check(d2.stop() == 0, "exit code after SIGTERM")
cleanup(wd)
print("ok")
