"""The Fields maps' ``.npy`` files read with NumPy's own reader, against the
combined result in ``summary.json`` and the table ``fields.csv``: the same
numbers, bin for bin, in rows from the bottom of the map.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np

import discflow

SMALL = discflow.example_text("quickstart").replace("count = 2048", "count = 256").replace(
    "height = 83.0", "height = 30.0"
)


def test_field_maps_load_with_numpy_as_the_summary_and_the_table_hold_them(tmp_path):
    fields = {"type": "Fields", "bin": 1.0, "region": [-8.0, -1.0, 8.0, 12.0]}
    scenario = discflow.Scenario.from_toml(
        SMALL,
        set={"run.warmup": 50, "run.measure": 200, "run.replicas": 2, "observers": [fields]},
    )
    out = tmp_path / "fields"
    scenario.run(out=out, progress=False)
    point = json.loads((out / "summary.json").read_text())["points"][0]["observers"]["Fields"]
    grid = point["grid"]
    assert (grid["nx"], grid["ny"]) == (16, 13)
    table = list(csv.DictReader((out / "fields.csv").open()))
    assert len(table) == 16 * 13
    for name in ["area_fraction", "vy", "acceptance", "n_hit"]:
        values = np.load(out / f"fields-{name.replace('_', '-')}.npy")
        assert values.shape == (13, 16) and values.dtype == np.float64
        for k, v in enumerate(point[name]):
            iy, ix = divmod(k, 16)
            got = values[iy, ix]
            if v is None:
                assert math.isnan(got) and table[k][name] == ""
            else:
                assert got == v and float(table[k][name]) == v
        # row iy is at height y0 + (iy + 1/2) bin
        assert float(table[16]["y"]) == grid["y0"] + 1.5 * grid["bin"]
    # discs flow down the middle of the hopper: some bin has a negative vy
    assert np.nanmin(np.load(out / "fields-vy.npy")) < 0
