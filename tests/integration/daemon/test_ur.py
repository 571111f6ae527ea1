#!/usr/bin/python3
"""UR mode (FORMAT,UR): GET replies parse as URScript's socket_read_ascii_float(7) parses
them, in metres and rotation-vector radians, status 1 / 0 (empty) / -1 (error); JSON
requests get JSON replies with the same poses."""
import json
import math

from pvtest import *


def socket_read_ascii_float(line, n):
    """URScript's parser: "(f1,...,fn)" -> [n, f1..fn]; anything else -> [0]."""
    s = line.strip()
    if not (s.startswith("(") and s.endswith(")")):
        return [0]
    parts = s[1:-1].split(",")
    if len(parts) != n:
        return [0]
    try:
        return [n] + [float(p) for p in parts]
    except ValueError:
        return [0]


wd = workdir("ur")
d = start_daemon(write_config(wd))
r = Robot(d.ports["tcp"])
check(r.ask("FORMAT,UR") == "OK,UR", "FORMAT,UR")
err = socket_read_ascii_float(r.ask("GET,100"), 7)
check(err[0] == 7 and err[1] == -1, f"GET before any TRIGGER in UR mode: {err}")
check(r.ask("TRIGGER").startswith("OK,"), "TRIGGER in UR mode")
check(r.ask("FORMAT,TEXT") == "OK,TEXT", "FORMAT,TEXT")
sid, objs = parse_all(r.ask("GET_ALL,60000"))
check(objs, "the scene has objects")
r.ask("FORMAT,UR")
for o in objs:
    v = socket_read_ascii_float(r.ask("GET,60000"), 7)
    check(v[0] == 7 and v[1] == 1, f"UR GET: {v}")
    for got, want in zip(v[2:5], (o["x"], o["y"], o["z"])):
        check(abs(got * 1000 - want) < 0.01, f"UR position {v[2:5]} m vs {o} mm")
    # Tool z down, turned by rz about the base z: rotation vector pi * (cos(rz/2), sin(rz/2), 0).
    half = math.radians(o["rz"]) / 2
    want = (math.pi * math.cos(half), math.pi * math.sin(half), 0.0)
    check(all(abs(a - b) < 1e-3 for a, b in zip(v[5:8], want)), f"UR rotation {v[5:8]} for rz {o['rz']}")
empty = socket_read_ascii_float(r.ask("GET"), 7)
check(empty == [7, 0, 0, 0, 0, 0, 0, 0], f"UR GET when empty: {empty}")

j = Robot(d.ports["tcp"])
reply = json.loads(j.ask(json.dumps({"cmd": "GET_ALL", "id": "q1"})))
check(reply.get("status") == "OK" and reply.get("id") == "q1" and reply.get("scene_id") == sid, f"JSON GET_ALL: {reply}")
check(len(reply["objects"]) == len(objs), "JSON GET_ALL object count")
check(abs(reply["objects"][0]["x"] - objs[0]["x"]) < 0.01, "JSON and text poses agree")
check(d.stop() == 0, "exit code after SIGTERM")
cleanup(wd)
print("ok")
