"""validation/campaign: a study runs once, its small files land in its
folder, and an unfinished study kept with `save` resumes on a fresh tree."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("DISCFLOW_BIN")

TINY = """name = "tiny"
seed = 7

[[particles]]
count = 60
diameter = 1.0

[[boundaries]]
type = "Hopper"
height = 20.0
angle = 0.4325
orifice = 4.0

[model]
type = "MonteCarlo"
proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }

[run]
warmup = 50
measure = 300
replicas = 3
"""


@pytest.fixture
def tree(tmp_path):
    """A copy of the campaign script in a bare tree with one tiny study."""
    if not BIN:
        pytest.skip("DISCFLOW_BIN not set")
    (tmp_path / "validation" / "tiny").mkdir(parents=True)
    shutil.copy(ROOT / "validation" / "campaign", tmp_path / "validation" / "campaign")
    (tmp_path / "tiny.toml").write_text(TINY)
    (tmp_path / "validation" / "tiny" / "args").write_text("# a tiny hopper\ntiny.toml\n--set\nrun.measure=400\n")
    return tmp_path


def campaign(tree, *args):
    env = dict(os.environ, DISCFLOW=str(Path(BIN).resolve()), THREADS="1", NICE="0")
    done = subprocess.run(
        ["bash", str(tree / "validation" / "campaign"), *args], capture_output=True, text=True, env=env
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_a_study_runs_once_and_keeps_its_small_files(tree):
    assert campaign(tree, "list").strip() == "pending  tiny (0 replicas in results/campaign/tiny, 0 kept in partial/)"
    campaign(tree, "run")
    folder = tree / "validation" / "tiny"
    for f in ["summary.json", "summary.csv", "run.json", "scenario.toml"]:
        assert (folder / f).is_file(), f
    assert "run.measure=400" in (folder / "run.json").read_text()
    assert campaign(tree, "list").strip() == "done     tiny"
    assert "tiny is done" in campaign(tree, "run", "tiny")


def test_a_saved_study_resumes_on_a_fresh_tree(tree):
    campaign(tree, "run")
    folder = tree / "validation" / "tiny"
    first = (folder / "summary.json").read_text()
    # keep its replicas as an unfinished study would be kept, then lose
    # everything but what would be committed
    out = campaign(tree, "save", "tiny")
    assert "kept 3 finished replicas" in out
    for f in ["summary.json", "summary.csv", "run.json", "scenario.toml"]:
        (folder / f).unlink()
    shutil.rmtree(tree / "results")
    out = campaign(tree, "run")
    assert "resumes from validation/tiny/partial (3 replicas)" in out
    assert (folder / "summary.json").read_text() == first
    assert not (folder / "partial").exists()
