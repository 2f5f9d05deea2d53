"""Interrupts of ``wormjax run`` (issue 21): SIGINT / SIGTERM mid-run checkpoint and exit 130 / 143
with one line on how to resume; ``--resume`` then ends with the uninterrupted run's best vector,
best cost and metrics (timing fields aside), no round listed twice; a start that fails removes
what it wrote.

The runs are in-process (``main([...])``, a thread sends the signal to this process once a
checkpoint exists), so that only the compiles cost time; a stray signal after the run is caught by
a handler of the test's own."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from wormjax.cli import main

ROOT = Path(__file__).parent.parent
CONFIG = ROOT / "experiments" / "legacy_parking.toml"
TINY = [
    "optimizer.name=memetic",  # the runner's mechanics on one stage (the default chains SNES)
    "memetic.pop_size=16",
    "memetic.local_steps=3",
    "memetic.max_rounds=18",
    "checkpoint.every_rounds=3",
    "output.plots=false",
    "output.progress=false",
    "experiment.max_seconds=0",
    "experiment.target_cost=-1",
]
TIMING = {"elapsed_s", "evals_per_s"}


def _start_run(out: Path, sets: list[str], **pipes) -> subprocess.Popen:
    """``wormjax run`` of the legacy config into ``out`` as a subprocess (text pipes ``pipes``)."""
    command = [sys.executable, "-m", "wormjax", "run", str(CONFIG), "--out", str(out)]
    return subprocess.Popen([*command, *_sets(sets)], cwd=tempfile.gettempdir(), text=True, **pipes)


def _sets(items):
    return [x for item in items for x in ("--set", item)]


@contextlib.contextmanager
def _signal_when(path: Path, signum: int):
    """Send ``signum`` to this process once ``path`` exists (a checkpoint folder: orbax renames
    it into place when complete); a signal that comes after the run is swallowed."""
    caught = []
    previous = {s: signal.signal(s, lambda n, f: caught.append(n)) for s in (2, 15)}
    done = threading.Event()

    def watch():
        while not done.is_set():
            if path.exists():
                os.kill(os.getpid(), signum)
                return
            time.sleep(0.005)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    try:
        yield caught
    finally:
        done.set()
        thread.join()
        for s, h in previous.items():
            signal.signal(s, h)


def _rows(run_dir: Path):
    lines = (run_dir / "metrics.jsonl").read_text().splitlines()
    return [{k: v for k, v in json.loads(x).items() if k not in TIMING} for x in lines]


def _assert_same_run(a: Path, b: Path):
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    assert sb["best_cost"] == sa["best_cost"] and sb["evaluations"] == sa["evaluations"]
    np.testing.assert_array_equal(np.load(b / "best.npy"), np.load(a / "best.npy"))
    assert _rows(b) == _rows(a)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("full") / "run"
    assert main(["run", str(CONFIG), "--out", str(out), *_sets(TINY)]) == 0
    return out


def test_sigint_then_sigterm_then_resume_equals_uninterrupted(uninterrupted, tmp_path, capsys):
    out = tmp_path / "run"
    capsys.readouterr()
    with _signal_when(out / "checkpoints" / "3", signal.SIGINT) as stray:
        status = main(["run", str(CONFIG), "--out", str(out), *_sets(TINY)])
    assert status == 130 and not stray
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted by SIGINT" in err[0]
    assert err[0].endswith(f"resume with: wormjax run --resume {out}")
    assert not (out / "summary.json").exists()
    steps = max(int(p.name) for p in (out / "checkpoints").iterdir() if p.name.isdigit())
    assert 3 <= steps < 15  # how soon the stop is noticed depends on the machine's load
    assert [r["round"] for r in _rows(out)] == list(range(1, steps + 1))  # metrics up to it
    # the best vector so far is not lost with the stop
    best_so_far = np.load(out / "best.npy")
    assert best_so_far.shape == np.load(uninterrupted / "best.npy").shape

    # a kill after a metrics row but before its checkpoint: the resume must not list it twice
    with open(out / "metrics.jsonl", "a") as f:
        f.write(json.dumps({"round": 999}) + "\n" + '{"round": 1000, "trunc')

    periodic = (steps // 3 + 1) * 3  # the resumed run's next periodic checkpoint, before round 18
    with _signal_when(out / "checkpoints" / str(periodic), signal.SIGTERM) as stray:
        status = main(["run", "--resume", str(out)])
    assert status == 143 and not stray
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted by SIGTERM" in err[0]

    assert main(["run", "--resume", str(out)]) == 0
    _assert_same_run(uninterrupted, out)
    assert [r["round"] for r in _rows(out)] == list(range(1, 19))


def test_failed_start_removes_what_it_made(tmp_path, capsys):
    out = tmp_path / "run"
    sets = [*_sets(TINY), "--set", f"task.network={tmp_path / 'missing.bnn'}"]
    assert main(["run", str(CONFIG), "--out", str(out), *sets]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.bnn" in err[0]
    assert not out.exists()  # neither a rerun nor --resume is blocked
    out.mkdir()  # a folder that existed before keeps existing, empty
    assert main(["run", str(CONFIG), "--out", str(out), *sets]) == 2
    assert out.is_dir() and not any(out.iterdir())


def test_too_many_devices_is_one_line_and_removes_the_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", os.environ.get("XLA_FLAGS", ""))  # the run asks XLA for more
    out = tmp_path / "run"
    args = ["run", str(CONFIG), "--out", str(out), *_sets([*TINY, "experiment.devices=4"])]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'experiment.devices' is 4: 4 devices asked for" in err[0]
    assert not out.exists()


def test_an_existing_run_is_never_removed(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.toml").write_text("[experiment]\n")
    assert main(["run", str(CONFIG), "--out", str(out), *_sets(TINY)]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert (out / "config.toml").read_text() == "[experiment]\n"


@pytest.mark.slow
def test_signal_during_compile_ends_at_once_and_resume_starts_over(uninterrupted, tmp_path):
    """A subprocess: during a compile the signal ends the process at once (status -SIGTERM);
    the folder has no round checkpointed, and --resume runs the whole search from the start."""
    out = tmp_path / "run"
    proc = _start_run(out, TINY, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    assert proc.stdout.readline().startswith("run folder:")
    time.sleep(1.0)  # building the task is quick; compiling the round takes seconds
    proc.send_signal(signal.SIGTERM)
    # at once (killed by the signal) in the compile; 143 if it came just before it
    assert proc.wait(timeout=60) in (-signal.SIGTERM, 143)
    assert {p.name for p in (out / "checkpoints").glob("*") if p.name.isdigit()} <= {"0"}
    assert main(["run", "--resume", str(out)]) == 0
    _assert_same_run(uninterrupted, out)


@pytest.mark.slow
@pytest.mark.parametrize(
    "extra, every",
    [
        (["optimizer.name=memetic+gradient", "gradient.steps=6"], 3),
        (["optimizer.name=evosax.SNES", "evosax.pop_size=8", "evosax.max_rounds=12"], 3),
    ],
)
def test_interrupt_of_other_optimisers_resumes_exactly(tmp_path, extra, every):
    sets = [*TINY, *extra]
    full = tmp_path / "full"
    assert main(["run", str(CONFIG), "--out", str(full), *_sets(sets)]) == 0
    out = tmp_path / "run"
    n = len(_rows(full))
    with _signal_when(out / "checkpoints" / str(n - every), signal.SIGINT):
        assert main(["run", str(CONFIG), "--out", str(out), *_sets(sets)]) == 130
    assert main(["run", "--resume", str(out)]) == 0
    _assert_same_run(full, out)


def _wormjax(*args):
    return subprocess.run(
        [sys.executable, "-m", "wormjax", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),
        timeout=600,
    )


@pytest.mark.slow
@pytest.mark.parametrize("written, resumed", [(2, None), (2, 1), (1, 4)])
def test_interrupt_of_a_run_over_devices_resumes_exactly(tmp_path, written, resumed):
    """Subprocesses (the host devices must be asked for before JAX starts): SIGINT mid-run over
    ``experiment.devices=written``, then --resume (issue 22: with ``--devices resumed``, 1 the
    plain CPU), equals the uninterrupted run; a changed count is written to config.toml and
    environment.json."""
    sets = [*TINY, f"experiment.devices={written}"]
    full, out = tmp_path / "full", tmp_path / "run"
    r = _wormjax("run", CONFIG, "--out", full, *_sets(sets))
    assert r.returncode == 0, r.stderr
    proc = _start_run(out, sets, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while time.time() < deadline and not (out / "checkpoints" / "3").exists():
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=120)[1]
    assert proc.returncode == 130, err
    assert "resume with: wormjax run --resume" in err.strip().splitlines()[-1]
    more = [] if resumed is None else ["--devices", str(resumed)]
    r = _wormjax("run", "--resume", out, *more)
    assert r.returncode == 0, r.stderr
    _assert_same_run(full, out)
    if resumed is not None:
        assert f"devices = {resumed}" in (out / "config.toml").read_text()
        env = json.loads((out / "environment.json").read_text())
        assert env["resumed_devices"] == {"from": written, "to": resumed}


def test_resume_devices_are_checked_before_anything_runs(uninterrupted, tmp_path, capsys):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(uninterrupted, run)
    before = (run / "config.toml").read_text()
    capsys.readouterr()
    assert main(["run", "--resume", str(run), "--devices", "3"]) == 2  # 16 particles
    err = capsys.readouterr().err
    assert "--devices 3" in err and "experiment.devices" in err
    assert (run / "config.toml").read_text() == before  # nothing rewritten
    assert main(["run", str(CONFIG), "--out", str(tmp_path / "new"), "--devices", "2"]) == 2
    assert "--devices goes with --resume" in capsys.readouterr().err


@pytest.mark.slow
def test_interrupt_of_a_schedule_resumes_exactly(tmp_path):
    schedule = tmp_path / "schedule.toml"
    schedule.write_text(
        CONFIG.read_text()
        + '\n[[schedule]]\nname = "a"\nset = ["memetic.max_rounds=6"]\n'
        + '\n[[schedule]]\nname = "b"\nset = ["memetic.max_rounds=6"]\n'
    )
    full, out = tmp_path / "full", tmp_path / "run"
    assert main(["run", str(schedule), "--out", str(full), *_sets(TINY)]) == 0
    with _signal_when(out / "1-b" / "checkpoints" / "3", signal.SIGTERM):
        assert main(["run", str(schedule), "--out", str(out), *_sets(TINY)]) == 143
    assert not (out / "1-b" / "summary.json").exists()
    assert main(["run", "--resume", str(out)]) == 0
    for stage in ("0-a", "1-b"):
        _assert_same_run(full / stage, out / stage)
