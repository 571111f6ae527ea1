#!/usr/bin/python3
"""SIGHUP reloads the config and jobs without dropping connections; an invalid new config
keeps the running one and the log says why."""
import signal

from pvtest import *

wd = workdir("reload")
cfg = write_config(wd)
base = open(cfg).read()
d = start_daemon(cfg)
r = Robot(d.ports["tcp"])
expect = r.ask("JOB,tops")
check(expect.startswith("ERR,") and ",JOB," in expect, "JOB of a job the config does not have: " + expect)

model = [l.split(":", 1)[1].strip() for l in base.splitlines() if l.strip().startswith("- name:")][0]
open(cfg, "w").write(base + f"jobs:\n  - name: default\n  - name: tops\n    models: [{model}]\n")
d.proc.send_signal(signal.SIGHUP)
wait_stderr(d, "reload: 2 jobs active", 60)
check(r.ask("JOB,tops") == "OK,tops", "the new job, on the connection opened before the reload")
t = r.ask("TRIGGER")
check(t.startswith("OK,"), "TRIGGER with the reloaded job: " + t)
sid, objs = parse_all(r.ask("GET_ALL,60000"))
check(all(o["model"] == model for o in objs), f"job 'tops' finds only {model}: {objs}")

open(cfg, "w").write(base + "  frame_pool: 1\n")  # inside daemon:, below its minimum of 3
d.proc.send_signal(signal.SIGHUP)
line = wait_stderr(d, "keeping the running configuration", 60)
check("daemon.frame_pool" in line, "the log names the bad key: " + line)
check(r.ask("JOB,tops") == "OK,tops", "the running jobs stay after an invalid reload")
check(r.ask("TRIGGER").startswith("OK,"), "TRIGGER after an invalid reload")
check(d.stop() == 0, "exit code after SIGTERM")
cleanup(wd)
print("ok")
