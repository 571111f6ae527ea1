#!/usr/bin/python3
"""A robot triggers every simulated scene through pickvisiond (replay camera, projector on a
pymodbus I/O module) and gets the poses of that scene: exactly what `pickvision detect` finds
on that scene's bundle (the daemon's threaded stages give the offline result, and never the
poses of another scene), the replay loop gives the same poses again, and the coil is
switched on and off once per scene. How well those poses fit truth.json is printed; the
recognition's accuracy is measured by `pickvision eval` and bench/recognition."""
import json
import os
import subprocess

from pvtest import *

wd = workdir("poses")
io = start_pymodbus()
cfg = write_config(wd, projector_port=io.ports["port"])
d = start_daemon(cfg)
r = Robot(d.ports["tcp"])
check(r.ask("PING") == "OK,PONG", "PING")
early = r.ask("GET,100")
check(early.startswith("ERR,") and "NOT_TRIGGERED" in early, "GET before any TRIGGER: " + early)

names = scenes()
truths = [truth(s) for s in names]
PICKVISION = os.environ.get("PV_PICKVISION", "pickvision")
offline = []
for name in names:
    out = subprocess.run([PICKVISION, "detect", "--config", cfg, os.path.join(CELL_DIR, name)],
                         capture_output=True, text=True, timeout=120)
    line = json.loads(out.stdout.splitlines()[0])
    check(line["ok"], f"pickvision detect {name}: {line}")
    offline.append(line["objects"])


def same_poses(a, b):
    return len(a) == len(b) and all(
        x["model"] == y["model"] and all(abs(x[k] - y[k]) < 0.01 for k in ("x", "y", "z", "rz")) for x, y in zip(a, b))


results = []
for rnd in range(2):
    for k, name in enumerate(names):
        t = r.ask("TRIGGER")
        check(t.startswith("OK,"), "TRIGGER: " + t)
        sid = int(t.split(",")[1])
        got_id, objs = parse_all(r.ask("GET_ALL,60000"))
        check(got_id == sid, f"GET_ALL answered scene {got_id} after TRIGGER of scene {sid}")
        results.append(objs)
        own = matches(objs, truths[k])
        print(f"{name}: {len(objs)} objects, {own} of them on this scene's truth ({len(truths[k])} true)")
        for o in objs:
            print("  %-8s x %8.1f y %8.1f z %7.1f rz %6.1f score %.3f" % (o["model"], o["x"], o["y"], o["z"], o["rz"],
                                                                          o["score"]))
        check(same_poses(objs, offline[k]), f"{name}: the daemon's poses differ from pickvision detect's")
        for j, other in enumerate(offline):
            if j != k and other:
                check(not same_poses(objs, other), f"{name}: the poses are those of scene {names[j]}: scenes mixed?")

n = len(names)
for k in range(n):
    check(results[k] == results[n + k], f"{names[k]}: the second replay round gave other poses")

# GET hands out the objects of the latest scene in GET_ALL's order, then EMPTY.
last = results[-1]
sid = int(r.ask("STATUS").split(",")[2])
for i, o in enumerate(last):
    g = r.ask("GET").split(",")
    check(g[0] == "OK" and int(g[1]) == sid and int(g[2]) == len(last) - i - 1, "GET %d: %s" % (i, g))
    check(g[3] == o["model"] and abs(float(g[4]) - o["x"]) < 1e-3, "GET %d differs from GET_ALL" % i)
check(r.ask("GET") == f"EMPTY,{sid}", "GET after the last object")
check(r.ask("STATUS").startswith(f"OK,EMPTY,{sid},"), "STATUS after the last object")

check(d.stop() == 0, "pickvisiond exit code after SIGTERM")
io.stop()
coil = [json.loads(l) for l in io.proc.stdout.read().decode().splitlines() if l.strip()]
ons = sum(1 for c in coil if c["coil"] == 2 and c["on"])
offs = sum(1 for c in coil if c["coil"] == 2 and not c["on"])
check(ons == 2 * n and offs >= 2 * n, f"coil 2 switched on {ons} and off {offs} times for {2 * n} scenes")
check(all(c["coil"] == 2 for c in coil), "only the configured coil is written")
cleanup(wd)
print("ok")
