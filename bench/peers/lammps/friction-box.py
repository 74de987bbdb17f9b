#!/usr/bin/env python3
"""The frictional box in discflow and in LAMMPS, side by side.

N = 2048 discs with Cundall-Strack friction (mu = 0.5, LAMMPS's
gran/hooke/history defaults) settle for 3000 time units from the same
lattice in a box 83 wide; each run gives its centre-of-mass height and the
packing fraction of the band 2 <= y < 16. R runs of each (discflow's
replicas, LAMMPS's velocity seeds) give means and standard errors, and a
Welch t test says whether the two codes differ. Each run is a whole
process on one thread, discflow and LAMMPS alternating; their wall times
give the speed ratio (best of each, and the median of the pairs).

    python3 friction-box.py [R]          # default R = 5; needs `lmp` and a built discflow

Prints one line per run, then the comparison.
"""

import math
import pathlib
import re
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[2]
DISCFLOW = ROOT / "target/release/discflow"
BAND = (2.0, 16.0)
WIDTH = 83.0


def discflow_run(replica: int, out: pathlib.Path) -> tuple[float, float, float]:
    """One discflow replica (the scenario's seed, replica `replica`): wall
    time, centre-of-mass height, discs in the band."""
    args = [
        str(DISCFLOW), "run", str(ROOT / "scenarios/bench/md-box.toml"),
        "--set", 'model.friction={type="CundallStrack", mu=0.5}',
        "--set", "model.dt=0.01", "--set", "run.warmup=2990", "--set", "run.measure=10",
        "--set", 'observers=[{type="Trajectory", every=10, final=true}]',
        "--set", f"seed={1000 + replica}",
        "--replicas", "1", "--threads", "1", "--quiet", "--fresh", "--out", str(out),
    ]
    start = time.perf_counter()
    subprocess.run(args, check=True)
    wall = time.perf_counter() - start
    text = (out / "trajectories/p0000-r0000.xyz").read_text().splitlines()
    # the last frame: its particle lines, y the third field
    n = int(text[0])
    last = text[-n:]
    ys = [float(line.split()[2]) for line in last]
    return wall, sum(ys) / n, sum(BAND[0] <= y < BAND[1] for y in ys)


def lammps_run(seed: int) -> tuple[float, float, float]:
    start = time.perf_counter()
    done = subprocess.run(
        ["lmp", "-in", "friction-box.in", "-var", "seed", str(seed), "-log", "none", "-echo", "none"],
        cwd=HERE, check=True, capture_output=True, text=True,
    )
    wall = time.perf_counter() - start
    found = re.search(r"RESULT (\S+) (\S+)", done.stdout)
    if not found:
        raise SystemExit(f"no RESULT line from LAMMPS (seed {seed}):\n{done.stdout[-2000:]}")
    return wall, float(found.group(1)), float(found.group(2))


def mean_se(xs: list[float]) -> tuple[float, float]:
    m = sum(xs) / len(xs)
    var = sum((x - m) ** 2 for x in xs) / (len(xs) - 1)
    return m, math.sqrt(var / len(xs))


def main() -> None:
    r = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    ours, theirs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(r):
            d = discflow_run(k, pathlib.Path(tmp) / f"r{k}")
            ours.append(d)
            print(f"discflow replica {k}: {d[0]:7.2f} s, y_cm {d[1]:.4f}, band {d[2]:.0f}", flush=True)
            l = lammps_run(11 + k)
            theirs.append(l)
            print(f"LAMMPS   seed {11 + k}:    {l[0]:7.2f} s, y_cm {l[1]:.4f}, band {l[2]:.0f}", flush=True)
    area = WIDTH * (BAND[1] - BAND[0])
    phi = lambda runs: [c * math.pi / 4 / area for (_, _, c) in runs]
    for name, a, b in [("y_cm", [x[1] for x in ours], [x[1] for x in theirs]), ("phi(2<=y<16)", phi(ours), phi(theirs))]:
        (ma, sa), (mb, sb) = mean_se(a), mean_se(b)
        t = (ma - mb) / math.sqrt(sa**2 + sb**2) if sa or sb else float("inf")
        print(f"{name}: discflow {ma:.5f} ± {sa:.5f}, LAMMPS {mb:.5f} ± {sb:.5f}, Welch t = {t:.2f} ({r} + {r} runs)")
    ratios = sorted(l[0] / d[0] for d, l in zip(ours, theirs))
    best = min(l[0] for l in theirs) / min(d[0] for d in ours)
    print(f"speed: LAMMPS / discflow wall time, best {best:.2f}x, median of {r} pairs {ratios[len(ratios) // 2]:.2f}x")


if __name__ == "__main__":
    main()
