#!/usr/bin/python3
"""mbpoll, acting as the PLC, runs the command / request-id handshake of the PLC map (§8)
against pickvisiond and reads the poses as float32 in ABCD and in CDAB word order; they are
the poses the robot protocol reports for the same scene."""
import re
import subprocess

from pvtest import *


def mbpoll(port, *args):
    out = subprocess.run(["mbpoll", "-m", "tcp", "-p", str(port), "-a", "1", "-0", "-1", "-o", "5", *args],
                         capture_output=True, text=True, timeout=30)
    check(out.returncode == 0, "mbpoll %s: %s %s" % (" ".join(args), out.stdout[-500:], out.stderr[-500:]))
    return out.stdout


def read_regs(port, first, count):
    out = mbpoll(port, "-t", "4", "-r", str(first), "-c", str(count), "127.0.0.1")
    regs = {int(a): int(v) & 0xFFFF for a, v in re.findall(r"^\[(\d+)\]:\s+(-?\d+)", out, flags=re.M)}
    check(len(regs) == count, "mbpoll read %d of %d registers: %s" % (len(regs), count, out))
    return [regs[first + i] for i in range(count)]


def read_floats(port, big_endian):
    args = ["-t", "4:float", "-r", "20", "-c", "6"] + (["-B"] if big_endian else []) + ["127.0.0.1"]
    out = mbpoll(port, *args)
    vals = [float(v) for v in re.findall(r"^\[\d+\]:\s+(\S+)", out, flags=re.M)]
    check(len(vals) == 6, "float read: " + out)
    return vals


def command(port, cmd, request_id, arg=0):
    mbpoll(port, "-t", "4", "-r", "0", "127.0.0.1", str(cmd), str(request_id), str(arg))
    wait_until(lambda: read_regs(port, 10, 1)[0] == request_id, 90, f"acknowledgement of request {request_id}")
    return read_regs(port, 10, 7)  # HR10..HR16


def close_to(floats, obj):
    return all(abs(a - b) < 0.01 for a, b in zip(floats[:4], (obj["x"], obj["y"], obj["z"], obj["rz"])))


models = [l.split(":", 1)[1].strip() for l in open(os.path.join(CELL_DIR, "cell.yaml")) if
          l.strip().startswith("- name:")]

for order in ("ABCD", "CDAB"):
    wd = workdir("plc")
    extra = "" if order == "ABCD" else "  float_word_order: CDAB\n"
    d = start_daemon(write_config(wd, daemon_extra=extra))
    plc = d.ports["modbus"]
    robot = Robot(d.ports["tcp"])
    regs = command(plc, 1, 101)  # TRIGGER
    sid, objs = parse_all(robot.ask("GET_ALL,60000"))
    check(regs[4] == sid & 0xFFFF, f"HR14 scene id {regs[4]}, robot protocol says {sid}")
    check(len(objs) > 0, "the scene has objects (simulated pallet)")
    # The PLC acknowledges once the result is in place: state done, first object described.
    check(regs[1] == 2, f"HR11 state after TRIGGER: {regs[1]}")
    check(regs[5] == len(objs) - 1, f"HR15 remaining {regs[5]} for {len(objs)} objects")
    check(regs[6] == models.index(objs[0]["model"]), f"HR16 model index {regs[6]} for {objs[0]['model']}")
    right = read_floats(plc, big_endian=(order == "ABCD"))
    wrong = read_floats(plc, big_endian=(order != "ABCD"))
    check(close_to(right, objs[0]), f"{order}: PLC pose {right[:4]} differs from the robot's {objs[0]}")
    check(not close_to(wrong, objs[0]), f"{order}: the other word order reads the same values")
    check(0 < right[4] <= 1.0, f"score {right[4]}")
    # NEXT walks the pick order; then EMPTY.
    for i in range(1, len(objs)):
        regs = command(plc, 2, 101 + i)
        check(regs[1] == 2 and regs[5] == len(objs) - 1 - i, f"NEXT {i}: state {regs[1]} remaining {regs[5]}")
        check(close_to(read_floats(plc, order == "ABCD"), objs[i]), f"NEXT {i}: pose differs from GET_ALL")
    regs = command(plc, 2, 200)
    check(regs[1] == 3, f"NEXT past the last object: state {regs[1]} (3 = empty)")
    # The daemon acts once per request id: the same id again changes nothing.
    mbpoll(plc, "-t", "4", "-r", "0", "127.0.0.1", "1", "200", "0")
    check(read_regs(plc, 10, 5)[4] == sid & 0xFFFF, "a repeated request id triggered a new scene")
    hb = read_regs(plc, 13, 1)[0]
    wait_until(lambda: read_regs(plc, 13, 1)[0] != hb, 5, "heartbeat HR13 change")
    robot.close()
    check(d.stop() == 0, "exit code after SIGTERM")
    cleanup(wd)
    print(f"{order}: ok, {len(objs)} objects read by the PLC")
print("ok")
