"""The experiment runner: config errors, resume after SIGKILL equals an uninterrupted run, outputs."""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from wormjax.experiments.config import (
    ConfigError,
    apply_overrides,
    config_from_dict,
    config_to_toml,
    load_config,
)
from wormjax.io import read_bnn

ROOT = Path(__file__).parent.parent
CONFIG = ROOT / "experiments" / "legacy_parking.toml"
SMALL = [
    "optimizer.name=memetic",  # the runner's mechanics on one stage (the default chains SNES)
    "memetic.pop_size=16",
    "memetic.local_steps=3",
    "memetic.max_rounds=6",
    "checkpoint.every_rounds=1",
    "output.plots=false",
    "output.progress=false",
    "experiment.max_seconds=0",
    "experiment.target_cost=-1",
]


def wormjax(*args):
    return subprocess.run(
        [sys.executable, "-m", "wormjax", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),
        env=dict(os.environ),
        timeout=600,
    )


def _sets(items):
    return [x for item in items for x in ("--set", item)]


def test_shipped_config_loads_and_round_trips():
    c = load_config(CONFIG)
    assert c.experiment.target_cost == 0.0845 and c.task.network == "opt_1"
    assert config_from_dict(__import__("tomllib").loads(config_to_toml(c))) == c


@pytest.mark.parametrize(
    "overrides, match",
    [
        (
            ["memetic.pop_sise=8"],
            r"unknown config key 'memetic.pop_sise'. Did you mean 'memetic.pop_size'\? Valid keys: memetic.pop_size",
        ),
        (["memtic.pop_size=8"], r"unknown config key 'memtic'. Did you mean 'memetic'"),
        (["memetic.pop_size=8.5"], r"'memetic.pop_size' must be int, got 8.5"),
        (
            ["experiment.mode=annealing"],
            r"'experiment.mode' is 'annealing' but 'optimizer.name' is 'memetic\+evosax.SNES.*keep one",
        ),
        (["optimizer.name=annealing"], r"'optimizer.name' is 'annealing'; .*memetic, gradient"),
        (["memetic.elite_fraction=0"], r"\[memetic\] MemeticConfig: elite_fraction"),
        (["memetic"], r"expected section.key=value"),
    ],
)
def test_config_errors_name_the_key(overrides, match):
    with pytest.raises(ConfigError, match=match):
        load_config(CONFIG, overrides)


def test_override_values_are_toml():
    raw = apply_overrides({}, ["experiment.name=abc", "memetic.pop_size=8", "output.plots=false"])
    assert raw == {
        "experiment": {"name": "abc"},
        "memetic": {"pop_size": 8},
        "output": {"plots": False},
    }


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "full"
    r = wormjax("run", CONFIG, "--out", out, *_sets(SMALL))
    assert r.returncode == 0, r.stderr
    return out


def test_run_folder_contents(uninterrupted):
    names = {p.name for p in uninterrupted.iterdir()}
    assert {
        "config.toml",
        "environment.json",
        "metrics.jsonl",
        "checkpoints",
        "best.json",
        "best.bnn",
        "summary.json",
    } <= names
    rows = [json.loads(x) for x in (uninterrupted / "metrics.jsonl").read_text().splitlines()]
    assert [r["round"] for r in rows] == [1, 2, 3, 4, 5, 6]
    assert all(b["best_cost"] <= a["best_cost"] for a, b in zip(rows, rows[1:]))
    assert {"best_cost", "mean_cost", "evals_per_s", "nan_costs"} <= set(rows[0])
    env = json.loads((uninterrupted / "environment.json").read_text())
    assert env["seed"] == 0 and env["versions"]["jax"] and env["device"].startswith("cpu")
    assert env["rollout"] == "xla" and "cpu" in env["rollout_reason"]  # auto: XLA off a GPU
    summary = json.loads((uninterrupted / "summary.json").read_text())
    best = read_bnn(uninterrupted / "best.bnn")
    assert best.n_neurons == 28 and summary["best_cost"] == rows[-1]["best_cost"]


def run_killed_after_checkpoint(out, sets, step):
    """``wormjax run CONFIG --out out`` with ``sets``, SIGKILLed once checkpoint ``step`` is
    complete; then a half-written step folder is added (a crash mid-write can leave one: resume
    must skip it)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "wormjax", "run", str(CONFIG), "--out", str(out), *_sets(sets)],
        cwd=tempfile.gettempdir(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "checkpoints" / str(step)).exists():
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "summary.json").exists()  # it really was cut short
    half = out / "checkpoints" / "999"
    half.mkdir(parents=True, exist_ok=True)
    (half / "_CHECKPOINT_METADATA").write_text("{trunc")


def assert_same_result(resumed, full):
    """Two run folders hold the same result: best cost, evaluations, best vector and circuit."""
    a = json.loads((full / "summary.json").read_text())
    b = json.loads((resumed / "summary.json").read_text())
    assert b["best_cost"] == a["best_cost"]
    assert b["evaluations"] == a["evaluations"]
    assert (resumed / "best.npy").read_bytes() == (full / "best.npy").read_bytes()
    assert (resumed / "best.bnn").read_text() == (full / "best.bnn").read_text()


def test_resume_after_sigkill_equals_uninterrupted(uninterrupted, tmp_path):
    out = tmp_path / "killed"
    run_killed_after_checkpoint(out, SMALL, 3)
    r = wormjax("run", "--resume", out)
    assert r.returncode == 0, r.stderr
    assert_same_result(out, uninterrupted)
    rows = [json.loads(x)["round"] for x in (out / "metrics.jsonl").read_text().splitlines()]
    assert rows[-1] == 6


def test_gradient_mode_runs_and_reports(tmp_path):
    out = tmp_path / "grad"
    sets = SMALL + [
        "optimizer.name=memetic+gradient",
        "gradient.steps=3",
        "gradient.truncate_steps=500",
    ]
    r = wormjax("run", CONFIG, "--out", out, *_sets(sets))
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in (out / "metrics.jsonl").read_text().splitlines()]
    grad = [x for x in rows if x["phase"] == "gradient"]
    assert [x["step"] for x in grad] == [1, 2, 3]
    assert all("nan_grads" in x and "grad_norm" in x for x in grad)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["gradient_steps"] == 3 and summary["optimizer"] == "memetic+gradient"
    assert summary["best_cost"] <= rows[5]["best_cost"]
    # the second stage starts from the first's best
    assert grad[0]["cost"] == pytest.approx(rows[5]["best_cost"], rel=1e-5)


def test_cli_errors(tmp_path):
    r = wormjax("run", CONFIG, "--set", "memetic.pop_sise=3")
    assert r.returncode == 2 and "Did you mean 'memetic.pop_size'" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    out = tmp_path / "x"
    out.mkdir()
    (out / "config.toml").write_text("")
    r = wormjax("run", CONFIG, "--out", out)
    assert r.returncode == 2 and "already holds a run" in r.stderr
    r = wormjax("run", "--resume", tmp_path / "nothing")
    assert r.returncode == 2 and "no such config file" in r.stderr
    shutil.rmtree(out)
