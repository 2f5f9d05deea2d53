"""The command line, run as a user would (a subprocess of ``python -m wormjax``)."""

import os
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from conftest import PARKING_DESIGN, load_oracle


def wormjax(*args, cwd=None):
    """Run the installed package from a neutral folder (so package data must be installed)."""
    env = dict(os.environ)
    if cwd is None:
        cwd = tempfile.gettempdir()
    return subprocess.run(
        [sys.executable, "-m", "wormjax", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


def test_bnn_info_opt_1():
    r = wormjax("bnn", "info", "opt_1")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "neurons: 28" in out and "synapses: 50" in out
    assert "constant    6" in out
    assert "gap_junction   10" in out and "excitatory     25" in out and "inhibitory     15" in out
    assert "2=-20 mV" in out and "trainable parameters: 50" in out
    assert "park binding: yes" in out


def test_bnn_simulate_writes_oracle_layout(tmp_path):
    out = tmp_path / "sim.csv"
    r = wormjax("bnn", "simulate", "npark", "--steps", 2000, "--out", out)
    assert r.returncode == 0, r.stderr
    header, ref = load_oracle("openloop_npark.csv")
    with open(out) as f:
        assert f.readline().strip().split(",") == header
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    assert got.shape == ref.shape
    np.testing.assert_array_equal(got[:, 0], ref[:, 0])
    assert np.abs(got[:, 1:] - ref[:, 1:]).max() < 1e-3


def test_bnn_park_prints_cost_last_and_writes_oracle_columns(tmp_path):
    out = tmp_path / "park.csv"
    r = wormjax("bnn", "park", "opt_1", "--out", out)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("cost=")
    assert float(last[5:]) == pytest.approx(0.0844822377, rel=5e-3)
    header, ref = load_oracle("closed_opt_1_eval.csv")
    with open(out) as f:
        assert f.readline().strip().split(",") == header
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    assert got.shape == (2201, ref.shape[1])
    assert np.isnan(got[0, header.index("in_x_mV")])
    assert np.abs(got[:, 2:4] - ref[:2201, 2:4]).max() < 1e-3


def test_bnn_park_lenient_and_custom_trace(tmp_path):
    trace = tmp_path / "trace.dat"
    trace.write_text("0 0 0\n1 0.07 0\n2 0.1 0 0\n")
    r = wormjax("bnn", "park", "npark", "--out", tmp_path / "p.csv", "--trace", trace, "--lenient")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1].startswith("cost=")
    # float32 time after 200 steps is just below 2 s, so t = 2 is scored at step 201 (+ reset row)
    assert len(np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)) == 202


def test_convert_round_trip(tmp_path):
    assert wormjax("bnn", "convert", "opt_1", tmp_path / "o.json").returncode == 0
    assert wormjax("bnn", "convert", tmp_path / "o.json", tmp_path / "o.bnn").returncode == 0
    r = wormjax("bnn", "info", tmp_path / "o.bnn")
    assert r.returncode == 0 and "synapses: 50" in r.stdout


@pytest.mark.parametrize(
    "make, args, match",
    [
        (None, ["bnn", "info", "does_not_exist.bnn"], "no such file"),
        ("size 3\nex 0 5 1\n", ["bnn", "info", "{f}"], "{f}:2: neuron index 5 out of range"),
        ("", ["bnn", "simulate", "{f}", "--steps", "3", "--out", "x.csv"], "empty"),
        (
            "size 3\nex 0 1 1\n",
            ["bnn", "park", "{f}", "--out", "x.csv"],
            "does not have the park binding",
        ),
        (
            "size 3\n",
            ["bnn", "simulate", "{f}", "--steps", "-1", "--out", "x.csv"],
            "argument --steps: must be in 0..",
        ),
        (
            "size 3\n",
            ["bnn", "simulate", "{f}", "--steps", "2", "--out", "x.csv", "--solver", "x"],
            "Unknown solver",
        ),
        (
            "size 3\n",
            ["bnn", "park", "opt_1", "--out", "x.csv", "--trace", "{f}"],
            "{f}:1: a trace point",
        ),
    ],
)
def test_errors_are_one_line_and_nonzero(tmp_path, make, args, match):
    f = tmp_path / "bad.bnn"
    if make is not None:
        f.write_text(make)
    args = [a.replace("{f}", str(f)) for a in args]
    r = wormjax(*args, cwd=tmp_path)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("wormjax: error: ")
    assert match.replace("{f}", str(f)) in lines[0]


PARKING = str(PARKING_DESIGN)


def test_design_build_and_plots(tmp_path):
    r = wormjax(
        "design", "build", PARKING, "--out", tmp_path / "p.json", "--plot", tmp_path / "p.png"
    )
    assert r.returncode == 0, r.stderr
    assert "25 neurons, 48 synapses" in r.stdout and "layered 0.680" in r.stdout
    assert (tmp_path / "p.png").stat().st_size > 10_000
    r = wormjax("plot", "circuit", tmp_path / "p.json", "--out", tmp_path / "c.svg")
    assert r.returncode == 0, r.stderr
    r = wormjax("plot", "traces", "opt_1", "--park", "--steps", "300", "--out", tmp_path / "t.png")
    assert r.returncode == 0, r.stderr
    r = wormjax("analyze", "pathways", PARKING)
    assert r.returncode == 0 and r.stdout.strip().endswith("18 sensory -> motor pathway(s)")


def test_analyze_operators_json(tmp_path):
    r = wormjax(
        "analyze",
        "operators",
        "--json",
        "--steps",
        "1500",
        "--trials",
        "4",
        "--out",
        tmp_path / "o.png",
    )
    assert r.returncode == 0, r.stderr
    import json

    d = json.loads(r.stdout)
    assert set(d["operators"]) >= {"excitation", "sequencing", "conservation_weak"}
    assert d["operators"]["excitation"]["corr_at_0"] > 0.2


def test_bad_task_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "t"\nprimitives = ["a", "b"]\n[[relations]]\nkind = "temporal"\n'
        'first = "a"\nsecond = "c"\n'
    )
    r = wormjax("design", "build", bad, "--out", tmp_path / "x.json")
    assert r.returncode == 2
    assert r.stderr.strip() == (
        f"wormjax: error: {bad}: relations[0].second: unknown primitive 'c'; known: ['a', 'b']"
    )
