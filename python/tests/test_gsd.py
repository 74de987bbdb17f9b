"""GSD trajectories read back with HOOMD's own reader, the ``gsd`` package:
every frame against the extended-XYZ frame the same run wrote, float64
values bit for bit, the HOOMD schema's float32 values as the rounding of
them.

``gsd`` is installed by ``.ci/run``; elsewhere these tests are skipped
without it, unless ``DISCFLOW_REQUIRE_CLI=1`` (CI), where they fail.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import discflow

ROOT = Path(__file__).resolve().parents[2]

if os.environ.get("DISCFLOW_REQUIRE_CLI") == "1":
    import gsd.hoomd
else:
    gsd = pytest.importorskip("gsd")
    import gsd.hoomd

SMALL = discflow.example_text("quickstart").replace("count = 2048", "count = 256").replace(
    "height = 83.0", "height = 30.0"
)


def observers(every: float) -> list:
    return [
        {"type": "FlowRate"},
        {"type": "Trajectory", "every": every, "final": True},
        {"type": "Trajectory", "every": every, "final": True, "format": "gsd"},
    ]


def read_xyz(path: Path) -> list[dict]:
    """The frames of discflow's extended XYZ, every number parsed exactly,
    each property where the frame's Properties= puts it."""
    lines = path.read_text().splitlines()
    frames, k = [], 0
    while k < len(lines):
        n = int(lines[k])
        comment = lines[k + 1]
        head = dict(part.split("=", 1) for part in comment.split() if part.split("=", 1)[0] in ("Step", "Time"))
        origin = [float(v) for v in comment.split('Origin="')[1].split('"')[0].split()[:2]]
        lattice = [float(v) for v in comment.split('Lattice="')[1].split('"')[0].split()]
        spec = comment.split("Properties=")[1].split()[0].split(":")
        where, at = {}, 0
        for name, kind, count in zip(spec[0::3], spec[1::3], spec[2::3]):
            where[name] = (at, kind)
            at += int(count)
        rows = [line.split() for line in lines[k + 2 : k + 2 + n]]
        frame = {
            "step": int(head["Step"]),
            "time": float(head["Time"]),
            "origin": np.array(origin),
            "size": np.array([lattice[0], lattice[4]]),
            "names": list(where),
        }
        for name, (col, kind) in where.items():
            if name == "species":
                continue
            if name in ("pos", "velo"):
                frame[{"pos": "position", "velo": "velocity"}[name]] = np.array(
                    [[float(r[col]), float(r[col + 1])] for r in rows]
                )
            elif kind == "I":
                frame[name] = np.array([int(r[col]) for r in rows])
            else:
                frame[name] = np.array([float(r[col]) for r in rows])
        frames.append(frame)
        k += 2 + n
    return frames


def f32_xy(values: np.ndarray) -> np.ndarray:
    """An N x 2 array as HOOMD's N x 3 float32 (z = 0)."""
    out = np.zeros((len(values), 3), dtype=np.float32)
    out[:, :2] = values.astype(np.float32)
    return out


CASES = {
    # Tetris: counters, no velocities
    "monte-carlo": (SMALL, {"run.warmup": 50, "run.measure": 300}, 100, ["d1"]),
    # MD, bidisperse: velocities and two types
    "md-bidisperse": (
        (ROOT / "scenarios/paper/figA-md-bidisperse-round.toml").read_text(),
        {
            "particles.0.count": 150,
            "particles.1.count": 150,
            "model.dt": 0.01,
            "run.warmup": 20,
            "run.measure": 30,
        },
        10,
        ["d1", "d1.4"],
    ),
    # MD with friction: the real columns omega and angle, HOOMD's rotation chunks
    "md-friction": (
        discflow.example_text("bench-md-hopper-friction"),
        {"particles.0.count": 300, "model.dt": 0.01, "run.warmup": 20, "run.measure": 30},
        10,
        ["d1"],
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_gsd_frames_read_by_gsd_python_match_the_xyz_frames(tmp_path, case):
    text, overrides, every, types = CASES[case]
    scenario = discflow.Scenario.from_toml(
        text, set={**overrides, "run.replicas": 1, "observers": observers(every)}
    )
    scenario.run(out=tmp_path / case, progress=False)
    xyz = read_xyz(tmp_path / case / "trajectories/p0000-r0000.xyz")
    measure = overrides["run.measure"]
    assert len(xyz) == measure // every + 1

    with gsd.hoomd.open(tmp_path / case / "trajectories/p0000-r0000.gsd") as trajectory:
        assert len(trajectory) == len(xyz)
        for x, frame in zip(xyz, trajectory):
            c, p, log = frame.configuration, frame.particles, frame.log
            assert c.step == x["step"]
            assert c.dimensions == 2
            np.testing.assert_array_equal(
                c.box, np.array([*x["size"], 0, 0, 0, 0], dtype=np.float32)
            )
            # float64 log chunks: bit for bit
            assert log["discflow/time"][0] == x["time"]
            centre = log["discflow/box_centre"]
            np.testing.assert_allclose(centre, x["origin"] + x["size"] / 2, rtol=0, atol=1e-12)
            columns = [n for n in x["names"] if n not in ("species", "pos", "velo", "radius", "diameter", "active")]
            # the model's columns: the Tetris counters in Monte Carlo, none in
            # frictionless MD, the spin and angle of discs with friction
            assert columns == {"monte-carlo": ["n_hit", "n_no_hit"], "md-friction": ["omega", "angle"]}.get(case, [])
            for name in ("position", "velocity", "diameter", *columns, "active"):
                got = log[f"particles/discflow/{name}"]
                assert got.dtype == (np.uint8 if name == "active" else x[name].dtype), name
                np.testing.assert_array_equal(got, x[name], err_msg=name)
            # the HOOMD schema's float32 chunks: the rounding of those values
            assert p.N == len(x["position"])
            np.testing.assert_array_equal(p.position, f32_xy(x["position"] - centre))
            np.testing.assert_array_equal(p.velocity, f32_xy(x["velocity"]))
            np.testing.assert_array_equal(p.diameter, x["diameter"].astype(np.float32))
            assert p.types == types
            names = np.array(p.types)[p.typeid]
            np.testing.assert_array_equal(names, [f"d{d:g}" for d in x["diameter"]])
    moving = any(np.any(f["velocity"] != 0) for f in xyz)
    assert moving == case.startswith("md-")
    counting = any(np.any(f.get("n_no_hit", 0) != 0) for f in xyz)
    assert counting == (case == "monte-carlo")


def test_a_gsd_frame_starts_a_simulation_where_the_trajectory_left_it(tmp_path):
    scenario = discflow.Scenario.from_toml(
        SMALL, set={"run.warmup": 50, "run.measure": 200, "run.replicas": 1, "observers": observers(100)}
    )
    scenario.run(out=tmp_path / "first", progress=False)
    path = tmp_path / "first/trajectories/p0000-r0000.gsd"
    with gsd.hoomd.open(path) as trajectory:
        last = trajectory[-1]
        centre = last.log["discflow/box_centre"]
        positions = last.log["particles/discflow/position"]
        np.testing.assert_array_equal(
            last.particles.position[:, :2], (positions - centre).astype(np.float32)
        )
    placement = {"type": "FromFile", "file": str(path), "frame": -1}
    sim = discflow.Simulation(discflow.Scenario.from_toml(SMALL, set={"placement": placement}))
    np.testing.assert_array_equal(sim.positions, positions)
    np.testing.assert_array_equal(sim.counters["n_hit"], last.log["particles/discflow/n_hit"])


def test_rotating_discs_carry_hoomds_orientation_angular_momentum_and_moment_of_inertia(tmp_path):
    text, overrides, every, _ = CASES["md-friction"]
    scenario = discflow.Scenario.from_toml(
        text, set={**overrides, "run.replicas": 1, "observers": observers(every)}
    )
    scenario.run(out=tmp_path / "friction", progress=False)
    spinning = False
    with gsd.hoomd.open(tmp_path / "friction/trajectories/p0000-r0000.gsd") as trajectory:
        for frame in trajectory:
            log, p = frame.log, frame.particles
            omega, angle = log["particles/discflow/omega"], log["particles/discflow/angle"]
            d = log["particles/discflow/diameter"]
            inertia = d * d * d * d / 8  # a uniform disc of mass d², I = m d² / 8
            zero = np.zeros_like(d)
            np.testing.assert_array_equal(
                p.moment_inertia, np.stack([zero, zero, inertia], axis=1).astype(np.float32)
            )
            half = angle / 2
            q = np.stack([np.cos(half), zero, zero, np.sin(half)], axis=1)
            np.testing.assert_allclose(p.orientation, q.astype(np.float32), rtol=1e-6, atol=1e-7)
            momentum = 2 * inertia * omega
            angmom = np.stack([-momentum * np.sin(half), zero, zero, momentum * np.cos(half)], axis=1)
            np.testing.assert_allclose(p.angmom, angmom.astype(np.float32), rtol=1e-6, atol=1e-12)
            spinning |= bool(np.any(omega != 0))
    assert spinning, "no disc ever turned"
