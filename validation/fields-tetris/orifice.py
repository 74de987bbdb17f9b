"""Region averages of the Fields maps near the orifice, per replica, then
their mean and standard error across replicas, for each sweep point.

    python3 validation/fields-tetris/orifice.py RUN_FOLDER

RUN_FOLDER is the output of `discflow run scenarios/studies/fields-tetris.toml`
(its replicas/*.json hold each replica's sums). Only the standard library.
"""
import glob
import json
import math
import os
import sys

# regions in the lab frame (units of d): the throat of the orifice, and the
# band from the throat up to the obstacle's lower edge at H = 13.5
REGIONS = {
    "throat (|x| < 3, 0 < y < 3)": lambda x, y: abs(x) < 3 and 0 < y < 3,
    "below the obstacle (|x| < 3, 3 < y < 8.8)": lambda x, y: abs(x) < 3 and 3 < y < 8.8,
    "beside the obstacle (3 < |x| < 9, 9 < y < 18)": lambda x, y: 3 < abs(x) < 9 and 9 < y < 18,
}


def region_means(fields, inside):
    g = fields["grid"]
    s = fields["sums"]
    bins = [
        k
        for k in range(g["nx"] * g["ny"])
        if inside(g["x0"] + (k % g["nx"] + 0.5) * g["bin"], g["y0"] + (k // g["nx"] + 0.5) * g["bin"])
    ]
    area = sum(s["area"][k] for k in bins) / (fields["samples"] * g["bin"] ** 2 * len(bins))
    moved = sum(s["moved"][k] for k in bins)
    tried = sum(s["tried"][k] for k in bins)
    return {
        "area fraction": area,
        "vy (d per cycle)": sum(s["vy"][k] for k in bins) / moved if moved else float("nan"),
        "acceptance": sum(s["accepted"][k] for k in bins) / tried if tried else float("nan"),
        "|n_hit|": sum(s["n_hit"][k] for k in bins) / tried if tried else float("nan"),
    }


def mean_se(values):
    n = len(values)
    m = sum(values) / n
    var = sum((v - m) ** 2 for v in values) / (n - 1) if n > 1 else float("nan")
    return m, math.sqrt(var / n)


def main(folder):
    summary = json.load(open(os.path.join(folder, "summary.json")))
    for k, point in enumerate(summary["points"]):
        params = ", ".join(f"{p} = {point['params'][p]}" for p in summary["sweep"])
        flow = point["flow_rate"]
        print(f"point {k}: {params}; J = {flow['mean']:.5f} ± {flow['stderr']:.5f} per cycle")
        files = sorted(glob.glob(os.path.join(folder, "replicas", f"p{k:04d}-r*.json")))
        replicas = [json.load(open(f)) for f in files]
        replicas = [r["observers"]["Fields"] for r in replicas if not r.get("clogged")]
        for name, inside in REGIONS.items():
            per = [region_means(f, inside) for f in replicas]
            cells = [f"{q} {mean_se([p[q] for p in per])[0]:.5f} ± {mean_se([p[q] for p in per])[1]:.5f}" for q in per[0]]
            print(f"  {name}: " + "; ".join(cells) + f" ({len(per)} replicas)")


if __name__ == "__main__":
    main(sys.argv[1])
