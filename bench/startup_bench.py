#!/usr/bin/python3
"""Start-up of the dimkit binary: wall time of whole processes (median of N runs) for
`--version`, `match --help`, and the fixed cost of commands that do work on tiny inputs, beside
/bin/true (the cost of starting any process here) in the same run; and how many shared libraries
each loads (LD_DEBUG=files).

Usage: bench/startup_bench.py [DIMKIT] [RUNS]   (default build/apps/dimkit, 20)
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
dimkit = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build", "apps", "dimkit")
runs = int(sys.argv[2]) if len(sys.argv) > 2 else 20
sample = os.path.join(root, "data-samples", "default")
tmp = tempfile.mkdtemp(prefix="dimkit-startup-")

cases = [
    ("/bin/true (peer: any process)", ["/bin/true"]),
    ("dimkit --version", [dimkit, "--version"]),
    ("dimkit match --help", [dimkit, "match", "--help"]),
    ("dimkit info camera.json", [dimkit, "info", os.path.join(sample, "cameras", "v00.json")]),
    ("dimkit info image.tif", [dimkit, "info", os.path.join(sample, "images", "v00.tif")]),
    ("dimkit info lidar.las", [dimkit, "info", os.path.join(sample, "lidar", "lidar.las")]),
    ("dimkit match (bad --ref: parse, load, fail)", [dimkit, "match", os.path.join(sample, "scene.json"),
                                                   "--ref", "nope", "--out", os.path.join(tmp, "x.tif")]),
]


def libraries(cmd):
    env = dict(os.environ, LD_DEBUG="files")
    p = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return sum(1 for line in p.stderr.splitlines() if "calling init:" in line)


print(f"{'case':46s} {'median ms':>10s} {'min ms':>8s} {'libraries':>9s}")
for name, cmd in cases:
    if not os.path.exists(cmd[0]) or any(a.startswith(sample) and not os.path.exists(a) for a in cmd[1:]):
        print(f"{name:46s} skipped (missing {cmd[0]} or the sample)")
        continue
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append((time.perf_counter() - t0) * 1e3)
    print(f"{name:46s} {statistics.median(times):10.1f} {min(times):8.1f} {libraries(cmd):9d}")
