#!/usr/bin/env python3
"""Where the discs of a weak-gravity MD hopper are, frame by frame.

Reads a `Trajectory` observer's extended-XYZ file and writes one CSV row a
frame: the time, the discs in the hopper (below the top border), those
above it (in flight, fired up by the reinjection), the highest disc, and
the median and 99th-percentile speeds. in-flight.csv in this folder came
from the drain study's ShiftUp replica 0 (same seed, so the same run as
its p0000-r0000), with frames every 7,000 time units:

    discflow run scenarios/paper/md-jo.toml --replicas 1 --threads 1 \\
      --set model.gravity=8e-7 --set model.dt=0.05 --set run.warmup=0 \\
      --set run.measure=168000 \\
      --set 'observers=[{type="FlowRate", blocks=24},{type="Trajectory", every=7000.0}]' \\
      --out /tmp/in-flight
    python3 validation/md-weak-gravity-drain/in_flight.py \\
      /tmp/in-flight/trajectories/p0000-r0000.xyz 83 > validation/md-weak-gravity-drain/in-flight.csv

Standard library only.
"""

import math
import sys


def frames(path):
    with open(path) as f:
        while True:
            line = f.readline()
            if not line.strip():
                return
            n = int(line)
            header = f.readline()
            time = float(next(x for x in header.split() if x.startswith("Time=")).split("=")[1])
            rows = [f.readline().split() for _ in range(n)]
            # species, x, y, z, vx, vy, vz, radius, diameter, n_hit, n_no_hit, active
            yield time, [(float(r[2]), math.hypot(float(r[4]), float(r[5]))) for r in rows if r[-1] == "1"]


def main(path, top):
    print("time,in_hopper,above_top,highest_y,median_speed,p99_speed")
    for time, discs in frames(path):
        ys = sorted(y for y, _ in discs)
        speeds = sorted(s for _, s in discs)
        above = sum(y > top for y in ys)
        print(
            f"{time:g},{len(ys) - above},{above},{ys[-1]:.0f},"
            f"{speeds[len(speeds) // 2]:.4f},{speeds[int(0.99 * len(speeds))]:.3f}"
        )


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]))
