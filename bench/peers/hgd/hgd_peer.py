"""Times HGD's own hopper case (json/hopper.json5: nx = 50, ny = 100,
nm = 100, a central outlet 3 cells wide) step by step, through HGD's own
`time_step` (its C++ `move_voids`, then the outlet and the refill), with
plotting and saving turned off.

    PYTHONPATH=HGD-CLONE python hgd_peer.py HGD-CLONE [WARMUP_STEPS [TIMED_STEPS [REPEAT]]]

Each step, HGD's C++ loop visits every cell below the top row of every
micro-structural layer, nx (ny − 1) nm of them, and draws a swap for each
void there that may move: the cell visits per second are an upper bound
on its attempted swaps per second. The voids it may move are counted
before each timed step (outside the timing): their rate is the estimate
of its attempted swaps per second.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np


def main(argv: list[str]) -> int:
    src = argv[1]
    warmup = int(argv[2]) if len(argv) > 2 else 20
    timed = int(argv[3]) if len(argv) > 3 else 100
    repeat = int(argv[4]) if len(argv) > 4 else 3
    os.chdir(src)
    sys.path.insert(0, src)
    os.environ.setdefault("MPLBACKEND", "Agg")
    from HGD import main as hgd, params

    with open("json/hopper.json5") as f:
        d, p_init = params.load_file(f)
    sim = [values[0] for values in p_init.lists]  # the first case of its sweep
    for key, value in zip(p_init.list_keys, sim):
        d[key] = value
    # t_f only sizes its outlet record (nt steps); the steps are taken by hand
    d.update(plot=[], videos=[], save=[], t_f=1000.0)
    p = params.dict_to_class(d)
    p.this_sim, p.concurrent_index, p.folderName = "peer", 0, "/tmp/hgd-peer-output/"
    os.makedirs(p.folderName, exist_ok=True)
    p.set_defaults()
    state = hgd.init(p)
    p.save_inc = 1 << 62
    for _ in range(warmup):
        state = hgd.time_step(p, state)
    visits_per_step = p.nx * (p.ny - 1) * p.nm
    print(f"HGD hopper: nx = {p.nx}, ny = {p.ny}, nm = {p.nm}, outlet {2 * p.half_width + 1} cells, dt = {p.dt:.4g} s")
    for r in range(repeat):
        seconds, voids = 0.0, 0
        for _ in range(timed):
            s = state[0]
            nu = 1 - np.mean(np.isnan(s), axis=2)
            movable = np.isnan(s[:, :-1, :]) & (nu[:, :-1, None] < p.nu_cs) & ~p.boundary_mask[:, :-1, None]
            voids += int(movable.sum())
            start = time.perf_counter()
            state = hgd.time_step(p, state)
            seconds += time.perf_counter() - start
        print(
            f"repeat {r}: {timed} steps in {seconds:.3f} s: {visits_per_step * timed / seconds:.4g} cell visits/s, "
            f"{voids / seconds:.4g} movable voids/s (about {voids / timed:.0f} a step)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
