#!/usr/bin/python3
"""pickvisiond runs 2-D sorting jobs on a cell with ONE camera (a replay camera serving a
directory of single images, no `right:`, no projector, no stereo calibration):

- the jobs are taught and the plane calibrated with the real CLI (`pickvision teach`,
  `pickvision calibrate robot --plane`), one job with a grasp offset;
- a robot client switches jobs with JOB (and TRIGGER,<job>), TRIGGER answers, GET_ALL / GET
  return exactly the recognized parts `pickvision sort` prints for the same image (model,
  x, y, z, rz, pick order), and those lie on the generated parts' truth within tolerance;
- mbpoll, as the PLC, runs TRIGGER / NEXT / JOB: HR16 is the model's index in the active
  job's job file, HR20.. the poses of the robot protocol;
- a depalletize job on the single-camera cell is refused at start (exit 2) and on SIGHUP
  (the running jobs stay), with the error naming the job and the key."""
import json
import math
import os
import re
import signal
import subprocess

from pvtest import *

PICKVISION = os.environ.get("PV_PICKVISION", "pickvision")
GEN = os.environ.get("PV_SORT2D_SCENES", "pv_sort2d_scenes")
N_SCENES = 3

# The plane calibration: u right, v down in the image; robot x along u, y against v.
XY = ((0.5, 0.0, 100.0), (0.0, -0.5, 400.0))
GRASP = {"crank": (12.0, 0.0, 90.0)}  # template pixels from the centre of gravity, degrees


def run(argv, what, timeout=120):
    out = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    check(out.returncode == 0, f"{what}: exit {out.returncode}: {out.stdout[-800:]} {out.stderr[-800:]}")
    return out.stdout


def to_robot(u, v):
    return (XY[0][0] * u + XY[0][1] * v + XY[0][2], XY[1][0] * u + XY[1][1] * v + XY[1][2])


def wrap(a):
    a = math.fmod(a, 360.0)
    if a <= -180:
        a += 360
    if a > 180:
        a -= 360
    return a


wd = workdir("sort2d")
run([GEN, wd, str(N_SCENES), "700"], "pv_sort2d_scenes")
manifest = json.load(open(os.path.join(wd, "manifest.json")))
teach_angle = {t["model"]: t["angle"] for t in manifest["teach"]}

# Plane calibration from exact pairs on a grid (the robot touches 9 image points).
pairs = os.path.join(wd, "pairs.csv")
with open(pairs, "w") as f:
    f.write("u,v,x,y\n")
    for u in (50, 420, 790):
        for v in (50, 300, 550):
            x, y = to_robot(u, v)
            f.write(f"{u},{v},{x},{y}\n")
plane = os.path.join(wd, "plane.yaml")
run([PICKVISION, "calibrate", "robot", "--plane", "--pairs", pairs, "--out", plane], "calibrate robot --plane")

# Two jobs of the same parts, taught in opposite orders: the model index differs per job.
jobs = {"sort": os.path.join(wd, "job.yaml"), "sort_rev": os.path.join(wd, "rev", "job.yaml")}
os.makedirs(os.path.dirname(jobs["sort_rev"]))
order = {"sort": [t["model"] for t in manifest["teach"]]}
order["sort_rev"] = list(reversed(order["sort"]))
for job, models in order.items():
    for m in models:
        t = next(t for t in manifest["teach"] if t["model"] == m)
        g = GRASP.get(m, (0.0, 0.0, 0.0))
        run([PICKVISION, "teach", "--image", t["image"], "--roi", ",".join(str(x) for x in t["roi"]), "--name", m,
             "--job", jobs[job], "--plane", plane, "--grasp", ",".join(str(x) for x in g)], f"teach {m}")

# What `pickvision sort` prints for every scene image: the recognized parts, in order.
images = [s["image"] for s in manifest["scenes"]]
offline = []
for line in run([PICKVISION, "sort", "--job", jobs["sort"]] + images, "pickvision sort").splitlines():
    rec = json.loads(line)
    check(rec["ok"], "pickvision sort: " + line)
    offline.append([p for p in rec["parts"] if p["recognized"]])
check(len(offline) == N_SCENES, f"pickvision sort printed {len(offline)} lines for {N_SCENES} images")


def truth_pose(part, model):
    """Where the grasp of `model` lies on generated part `part`: robot x, y and rz."""
    turn = part["angle"] - teach_angle[model]  # the match angle: template (taught) -> scene
    dx, dy, dth = GRASP.get(model, (0.0, 0.0, 0.0))
    a = math.radians(turn)
    u = part["u"] + math.cos(a) * dx + math.sin(a) * dy
    v = part["v"] - math.sin(a) * dx + math.cos(a) * dy
    x, y = to_robot(u, v)
    return x, y, wrap(turn + dth)


def check_truth(objs, scene, what):
    """Every known part recognized once as its own model, near its true grasp; no other."""
    known = [p for p in scene["parts"] if p["model"] != "unknown"]
    check(len(objs) == len(known), f"{what}: {len(objs)} parts recognized, {len(known)} known parts lie there")
    worst_mm = worst_deg = 0.0
    for p in known:
        x, y, rz = truth_pose(p, p["model"])
        near = [o for o in objs if math.hypot(o["x"] - x, o["y"] - y) < 3.0]
        check(len(near) == 1 and near[0]["model"] == p["model"],
              f"{what}: part {p['model']} at ({x:.1f}, {y:.1f}) found as {near}")
        worst_mm = max(worst_mm, math.hypot(near[0]["x"] - x, near[0]["y"] - y))
        if p["model"] != "spacer":  # a disc with a hole: its angle is arbitrary
            worst_deg = max(worst_deg, abs(wrap(near[0]["rz"] - rz)))
    check(worst_mm < 1.0 and worst_deg < 1.5, f"{what}: worst error {worst_mm:.2f} mm, {worst_deg:.2f} deg")
    return worst_mm, worst_deg


def same(objs, parts):
    """The daemon's objects are `pickvision sort`'s recognized parts, in the same order."""
    return len(objs) == len(parts) and all(
        o["model"] == p["model"] and all(abs(o[k] - p[k]) < 0.0015 for k in ("x", "y", "z", "rz"))
        for o, p in zip(objs, parts))


for k, s in enumerate(manifest["scenes"]):
    objs = [dict(model=p["model"], x=p["x"], y=p["y"], z=p["z"], rz=p["rz"]) for p in offline[k]]
    mm, deg = check_truth(objs, s, f"pickvision sort, scene {k}")
    print(f"scene {k}: {len(objs)} parts, worst error {mm:.2f} mm, {deg:.2f} deg against the truth")

# The single-camera cell: no calibration, no models, one replay camera, two sort2d jobs.
cell_text = f"""cameras:
  left: {{driver: replay, id: "{os.path.join(wd, 'scenes')}"}}
jobs:
  - {{name: sort, mode: sort2d, sort2d: "{jobs['sort']}"}}
  - {{name: sort_rev, mode: sort2d, sort2d: "{jobs['sort_rev']}"}}
daemon:
  snapshot_dir: "{os.path.join(wd, 'snapshots')}"
"""
cfg = os.path.join(wd, "cell.yaml")
open(cfg, "w").write(cell_text)
d = start_daemon(cfg, replay=False, extra_args=["--log-level", "warn"])
r = Robot(d.ports["tcp"])
check(r.ask("PING") == "OK,PONG", "PING")
check(r.ask("JOB,sort_rev") == "OK,sort_rev", "JOB,sort_rev")
check(r.ask("JOB,sort") == "OK,sort", "JOB,sort")
for rnd in range(2):
    for k in range(N_SCENES):
        t = r.ask("TRIGGER")
        check(t.startswith("OK,"), "TRIGGER: " + t)
        sid, objs = parse_all(r.ask("GET_ALL,60000"))
        check(sid == int(t.split(",")[1]), f"GET_ALL answered scene {sid} after {t}")
        check(same(objs, offline[k]), f"round {rnd}, scene {k}: daemon {objs} != pickvision sort {offline[k]}")
    print(f"round {rnd}: {N_SCENES} scenes, the daemon's poses are pickvision sort's")

# SNAPSHOT of a sort2d scene: gray.png only (no pair), and sorting it offline gives the poses.
snap = r.ask("SNAPSHOT,sorted")
check(snap.startswith("OK,"), "SNAPSHOT: " + snap)
snap_dir = snap.split(",", 1)[1]
check(os.path.isfile(os.path.join(snap_dir, "gray.png")) and not os.path.exists(os.path.join(snap_dir, "left.png")),
      f"a sort2d snapshot holds gray.png only: {os.listdir(snap_dir)}")
meta = json.load(open(os.path.join(snap_dir, "meta.json")))
check(meta["job"] == "sort" and len(meta["objects"]) == len(offline[-1]), f"snapshot meta: {meta}")
again = json.loads(run([PICKVISION, "sort", "--job", jobs["sort"], os.path.join(snap_dir, "gray.png")], "sort snapshot"))
check(same(objs, [p for p in again["parts"] if p["recognized"]]), "pickvision sort on the snapshot's gray.png")

# TRIGGER,<job> switches the job; GET walks the same order, then EMPTY.
t = r.ask("TRIGGER,sort_rev")
sid = int(t.split(",")[1])
expect = offline[0]  # the replay loop is back at scene 0; the other job finds the same parts
for i, p in enumerate(expect):
    g = r.ask("GET,60000").split(",")
    check(g[0] == "OK" and int(g[1]) == sid and int(g[2]) == len(expect) - 1 - i and g[3] == p["model"] and
          abs(float(g[4]) - p["x"]) < 0.0015 and abs(float(g[5]) - p["y"]) < 0.0015, f"GET {i}: {g} vs {p}")
check(r.ask("GET") == f"EMPTY,{sid}", "GET after the last part")

# The PLC: JOB (command 3, job index in HR2), TRIGGER, NEXT; HR16 = index in that job's file.
class plc:
    """mbpoll as the PLC, as in tests/integration/daemon/test_plc.py."""

    @staticmethod
    def mbpoll(port, *args):
        out = subprocess.run(["mbpoll", "-m", "tcp", "-p", str(port), "-a", "1", "-0", "-1", "-o", "5", *args],
                             capture_output=True, text=True, timeout=30)
        check(out.returncode == 0, "mbpoll %s: %s %s" % (" ".join(args), out.stdout[-500:], out.stderr[-500:]))
        return out.stdout

    @staticmethod
    def read_regs(port, first, count):
        out = plc.mbpoll(port, "-t", "4", "-r", str(first), "-c", str(count), "127.0.0.1")
        regs = {int(a): int(v) & 0xFFFF for a, v in re.findall(r"^\[(\d+)\]:\s+(-?\d+)", out, flags=re.M)}
        check(len(regs) == count, "mbpoll read %d of %d registers: %s" % (len(regs), count, out))
        return [regs[first + i] for i in range(count)]

    @staticmethod
    def read_floats(port, big_endian):
        out = plc.mbpoll(port, "-t", "4:float", "-r", "20", "-c", "6", *(["-B"] if big_endian else []), "127.0.0.1")
        vals = [float(v) for v in re.findall(r"^\[\d+\]:\s+(\S+)", out, flags=re.M)]
        check(len(vals) == 6, "float read: " + out)
        return vals

    @staticmethod
    def command(port, cmd, request_id, arg=0):
        plc.mbpoll(port, "-t", "4", "-r", "0", "127.0.0.1", str(cmd), str(request_id), str(arg))
        wait_until(lambda: plc.read_regs(port, 10, 1)[0] == request_id, 60, f"acknowledgement of request {request_id}")
        return plc.read_regs(port, 10, 7)  # HR10..HR16


port = d.ports["modbus"]
rid = 300
for job_index, job in enumerate(("sort", "sort_rev")):
    rid += 1
    regs = plc.command(port, 3, rid, job_index)
    check(regs[1] != 4, f"PLC JOB {job}: state {regs[1]} (error {regs[2]})")
    check(r.ask("STATUS").split(",")[1] in ("EMPTY", "DONE", "IDLE"), "STATUS after a PLC job switch")
    rid += 1
    regs = plc.command(port, 1, rid)
    sid, objs = parse_all(r.ask("GET_ALL,60000"))
    check(regs[1] == 2 and regs[4] == sid & 0xFFFF, f"PLC TRIGGER {job}: state {regs[1]}, HR14 {regs[4]}, scene {sid}")
    check(len(objs) > 1, f"{job}: parts found")
    for i, o in enumerate(objs):
        if i:
            rid += 1
            regs = plc.command(port, 2, rid)
        check(regs[5] == len(objs) - 1 - i, f"{job} object {i}: HR15 {regs[5]}")
        check(regs[6] == order[job].index(o["model"]),
              f"{job} object {i}: HR16 {regs[6]} for {o['model']}, its index in {order[job]}")
        f = plc.read_floats(port, big_endian=True)
        check(all(abs(a - b) < 0.01 for a, b in zip(f[:4], (o["x"], o["y"], o["z"], o["rz"]))),
              f"{job} object {i}: PLC pose {f[:4]} vs {o}")
    rid += 1
    check(plc.command(port, 2, rid)[1] == 3, f"{job}: NEXT past the last part is EMPTY")
    print(f"PLC {job}: {len(objs)} parts, HR16 = index in the job file")
check(r.ask("STATUS").split(",")[1] == "EMPTY", "STATUS")

# SIGHUP with a depalletize job on this single-camera cell: refused, the running jobs stay.
bad = cell_text.replace("jobs:\n", "jobs:\n  - {name: pallet, mode: depalletize}\n")
open(cfg, "w").write(bad)
d.proc.send_signal(signal.SIGHUP)
line = wait_stderr(d, "reload: keeping the running configuration", 30)
check("pallet" in line and "jobs[0].mode" in line, "reload error names the job and the key: " + line)
t = r.ask("TRIGGER,sort")
check(t.startswith("OK,"), "TRIGGER after a refused reload: " + t)
check(parse_all(r.ask("GET_ALL,60000"))[1], "the sort job still runs after the refused reload")
r.close()
check(d.stop() == 0, "pickvisiond exit code after SIGTERM")

# --replay without `cameras:`: every job is sort2d, so the daemon runs one replay camera. A
# reload adding a depalletize job (a valid config by itself) is refused: the cameras of the
# running daemon change only with a restart.
replay_text = f"jobs:\n  - {{name: sort, mode: sort2d, sort2d: \"{jobs['sort']}\"}}\n" \
              f"daemon:\n  snapshot_dir: \"{os.path.join(wd, 'snapshots')}\"\n"
open(cfg, "w").write(replay_text)
d = start_daemon(cfg, replay=False, extra_args=["--replay", os.path.join(wd, "scenes"), "--log-level", "warn"])
r = Robot(d.ports["tcp"])
check(r.ask("TRIGGER").startswith("OK,"), "TRIGGER with --replay")
check(same(parse_all(r.ask("GET_ALL,60000"))[1], offline[0]), "--replay: the first image's poses")
open(cfg, "w").write(replay_text.replace("jobs:\n", "calibration: stereo.yaml\n"
                                                  "models: [{name: box, size_mm: [600, 400, 150]}]\n"
                                                  "jobs:\n  - {name: pallet}\n"))
d.proc.send_signal(signal.SIGHUP)
line = wait_stderr(d, "reload: keeping the running configuration", 30)
check("job 'pallet'" in line and "'mode'" in line and "single camera" in line, "reload refusal: " + line)
check(r.ask("TRIGGER,sort").startswith("OK,"), "TRIGGER after the refused reload (--replay)")
check(same(parse_all(r.ask("GET_ALL,60000"))[1], offline[1]), "--replay: the second image's poses")
r.close()
check(d.stop() == 0, "pickvisiond (--replay) exit code after SIGTERM")

# At start: the same config, and a single-camera cell without jobs (its default job is
# depalletize), are configuration errors: exit 2, naming the job / the key.
for text, needles in ((bad, ("jobs[0].mode", "pallet", "single-camera")),
                      (f"calibration: x.yaml\nmodels: [{{name: box, size_mm: [600, 400, 150]}}]\n"
                       f"cameras:\n  left: {{driver: replay, id: \"{os.path.join(wd, 'scenes')}\"}}\n",
                       ("'cameras'", "default", "depalletize"))):
    open(cfg, "w").write(text)
    p = subprocess.run([DAEMON, "--config", cfg, "--tcp-port", "0", "--modbus-port", "0", "--http-port", "0"],
                       capture_output=True, text=True, timeout=60)
    check(p.returncode == 2, f"pickvisiond on a single-camera cell with a depalletize job: exit {p.returncode}")
    check(all(n in p.stderr for n in needles), f"the error names {needles}: {p.stderr[-600:]}")
print("refused: depalletize on a single-camera cell, at start and on reload")
cleanup(wd)
print("ok")
