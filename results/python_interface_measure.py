#!/usr/bin/python3
"""Numbers of results/python_interface.md:
    PYTHONPATH=build/python /usr/bin/python3 results/python_interface_measure.py
"""
import os, resource, signal, tempfile, threading, time
import numpy as np
import bipedmc

def rss_mb():
    return int(open("/proc/self/statm").read().split()[1]) * resource.getpagesize() / 2**20

# 1. Overhead of the Python layer on simulate (paper study, 101 output rows).
paper = bipedmc.Study("studies/paper.toml")
t, inner = [], []
for _ in range(50):
    t0 = time.perf_counter(); s = bipedmc.simulate(paper); t.append(time.perf_counter() - t0); inner.append(s.wall_time)
print(f"simulate(paper): median {np.median(t)*1e3:.1f} ms per call, of which the C++ integration {np.median(inner)*1e3:.1f} ms")

# 2. Resident memory over 1000 simulate calls (200-row results), after 100 warm-up calls.
short = bipedmc.Study({"reference": {"duration": 0.02}, "integrator": {"dt_output": 1e-4}})
for _ in range(100): s = bipedmc.simulate(short)
before = rss_mb()
for _ in range(1000):
    s = bipedmc.simulate(short); _ = s.theta, s.series, s.metrics
print(f"RSS {before:.1f} MB -> {rss_mb():.1f} MB over 1000 simulate calls")

# 3. Ctrl-C latency: SIGINT 1 s into a 2000-sample campaign (blocks of 128), 2 threads.
d = tempfile.mkdtemp()
for out in (None, os.path.join(d, "c.h5")):
    sent = []
    timer = threading.Timer(1.0, lambda: (sent.append(time.perf_counter()), os.kill(os.getpid(), signal.SIGINT)))
    timer.start()
    try:
        bipedmc.campaign(paper, samples=2000, threads=2, out=out, progress=False)
    except KeyboardInterrupt:
        lat = time.perf_counter() - sent[0]
    kept = bipedmc.load(out).done if out else 0
    print(f"KeyboardInterrupt {lat*1e3:.0f} ms after SIGINT ({'file, ' + str(kept) + ' samples kept' if out else 'in memory'})")
