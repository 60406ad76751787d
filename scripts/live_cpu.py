#!/usr/bin/env python3
"""Where the CPU goes in a live run: `collinear track --source=virtual:DATA` (the virtual GigE rig
in a private network namespace, as scripts/demo_live.sh runs it) with every thread's CPU time.

  sudo python3 scripts/live_cpu.py BIN DATA F N OUT [more track flags...]

Runs N frame sets at F Hz, samples /proc/PID/task/*/stat (utime + stime) every 0.25 s and prints,
over the tracking window (from the first sample in which the GVSP stream threads gained CPU, for
the report's "frame sets: ... in T s"), each thread's CPU in creation (tid) order, then the
report's rate, latency, drop and GigE lines and the load average before and after. Writes
OUT.txt (report), OUT.csv (records), OUT.out (stdout/stderr), OUT.samples.json.

Threads in tid order (only some have names): the main thread (the tracker's thread), the image
cache's decoders (start-up only), the 4 fake cameras (VirtualRig::Start, one thread each: GVCP,
trigger checks, filling and sending GVSP), the rig's trigger monitor, then per GigE camera an
arv_gv_stream receiver and a GigeFrameSource worker (trigger, copy out of the Aravis buffer), the
source's capture thread, and the tracker's camera workers (one per camera; the last-created
threads)."""
import json
import os
import re
import subprocess
import sys
import time

binp, data, f, n, out = sys.argv[1:6]
extra = " ".join(sys.argv[6:])
tck = os.sysconf("SC_CLK_TCK")
load0 = open("/proc/loadavg").read().split()[:3]
cmd = (f"ip link set lo up && exec {binp} track --source=virtual:{data} --truth={data} "
       f"--frames={n} --track_fps={f} --report={out}.txt --output={out}.csv {extra}")
t_start = time.time()
p = subprocess.Popen(["unshare", "-n", "sh", "-c", cmd], stdout=open(out + ".out", "w"),
                     stderr=subprocess.STDOUT)
samples = []  # (t, {tid: (name, cpu_s)})
while p.poll() is None:
    snap = {}
    try:
        for tid in os.listdir(f"/proc/{p.pid}/task"):
            try:
                s = open(f"/proc/{p.pid}/task/{tid}/stat").read()
            except OSError:
                continue
            rest = s[s.rindex(")") + 2:].split()
            snap[tid] = (s[s.index("(") + 1:s.rindex(")")], (int(rest[11]) + int(rest[12])) / tck)
    except OSError:
        pass
    if snap:
        samples.append((time.time(), snap))
    time.sleep(0.25)
wall = time.time() - t_start
load1 = open("/proc/loadavg").read().split()[:3]
json.dump(samples, open(out + ".samples.json", "w"))
report = open(out + ".txt").read()
track_s = float(re.search(r"frame sets: \d+ in ([0-9.]+) s", report).group(1))


def stream_cpu(snap):
    return sum(cpu for name, cpu in snap.values() if name.startswith("arv_gv_stream"))


i0 = next(i for i in range(1, len(samples))
          if stream_cpu(samples[i][1]) > stream_cpu(samples[i - 1][1])) - 1
t0 = samples[i0][0]
i1 = max(i for i in range(len(samples)) if samples[i][0] <= t0 + track_s)
a, b = samples[i0][1], samples[i1][1]
window = samples[i1][0] - t0
rows = [(int(tid), b[tid][0], b[tid][1] - (a[tid][1] if tid in a else 0.0)) for tid in b]
total = sum(r[2] for r in rows)
print(f"F={f} N={n}: wall {wall:.1f} s (start-up {t0 - t_start:.1f} s), load "
      f"{' '.join(load0)} -> {' '.join(load1)}, exit {p.returncode}")
print(f"  tracking window {window:.1f} s: CPU {total:.2f} s = {total / window:.2f} cores")
for tid, name, cpu in sorted(rows):
    if cpu >= 0.02:
        print(f"  tid {tid:7d} {name:14s} {cpu:6.2f} s {100 * cpu / window:5.1f}% of a core "
              f"{100 * cpu / total:5.1f}% of the CPU")
for line in report.splitlines():
    if line.startswith(("frame sets:", "latency", "served at", "end to end",
                                                   "source timing")) or "complete," in line:
        print("  " + line.strip())
