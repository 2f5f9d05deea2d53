"""Bad input (issue 21): bounded sizes, float32-finite numbers, truncated files, one-line errors."""

import json
import re
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from wormjax.data import authors_file
from wormjax.io import (
    MAX_NEURONS,
    CircuitFileError,
    CircuitFileWarning,
    parse_bnn,
    read_bnn,
    read_circuit_json,
    write_bnn,
    write_circuit_json,
)
from wormjax.io import bnn as bnn_module
from wormjax.io import native as native_module
from wormjax.io.errors import atomic_write_text
from wormjax.io.mutate import SUITE_BASES, SUITE_SEED
from wormjax.io.mutate import mutants as mutated_files
from wormjax.io.tables import write_csv_table

# --- .bnn reader -------------------------------------------------------------------------------


@pytest.mark.parametrize("size", ["10000000", "2000000000", "1e12", "1e38"])
def test_huge_size_is_refused_at_once(size):
    t0 = time.perf_counter()
    with pytest.raises(CircuitFileError, match=r"h.bnn:1: size .* more than the 100,000 neurons"):
        parse_bnn(f"size {size}\nex 0 1 1\n", "h.bnn")
    with pytest.raises(CircuitFileError, match="more than the 100,000"):  # lenient too
        parse_bnn(f"size {size}\nex 0 1 1\n", "h.bnn", lenient=True)
    assert time.perf_counter() - t0 < 1.0


def test_size_at_the_maximum_loads():
    c = parse_bnn(f"size {MAX_NEURONS}\nex 0 {MAX_NEURONS - 1} 1\n")
    assert c.n_neurons == MAX_NEURONS and c.n_synapses == 1


def test_too_many_synapses_is_refused_in_both_modes(monkeypatch):
    monkeypatch.setattr(bnn_module, "MAX_SYNAPSES", 2)
    text = "size 4\nex 0 1 1\nex 1 2 1\nex 2 3 1\n"
    for lenient in (False, True):
        with pytest.raises(CircuitFileError, match=r"s.bnn:4: more than the 2 synapses"):
            parse_bnn(text, "s.bnn", lenient=lenient)


@pytest.mark.parametrize(
    "line",
    [
        "ex 0 1 1e39",
        "inh 0 1 -1e39",
        "gj 0 1 3.5e38",
        "cm 0 1e39",
        "const 0 1e39",
        "const 0 -1e39",
        "def W 1e39",
        "ex 0 1 inf",
        "cm 0 nan",
    ],
)
def test_numbers_beyond_float32_are_errors_naming_the_line(line):
    text = f"size 3\n{line}\n"
    with pytest.raises(CircuitFileError, match=r"^f.bnn:2: .*(float32|finite)") as info:
        parse_bnn(text, "f.bnn")
    assert info.value.line == 2
    with pytest.warns(CircuitFileWarning, match=r"f.bnn:2: .*line skipped"):
        c = parse_bnn(text, "f.bnn", lenient=True)
    assert c.n_synapses == 0


def test_largest_float32_and_tiny_capacitance():
    c = parse_bnn("size 2\nex 0 1 3.4e38\ncm 1 1e-40\n")
    assert c.synapses[0].w == 3.4e38 and c.neurons[1].cm == 1e-40  # a float32 subnormal: > 0
    with pytest.raises(CircuitFileError, match="capacitance must be > 0 in float32"):
        parse_bnn("size 2\ncm 1 1e-46\n")  # rounds to 0 in float32


def test_last_line_without_newline_is_truncation():
    text = authors_file("opt_1.bnn").read_text()
    assert text.endswith("ex 26 27 1\n")
    n = len(text.splitlines())
    mid_number = text[: text.index("inh 21 27 1.95828") + len("inh 21 27 1.")]  # parses as 1.0
    for cut, line in ((text[:-1], n), (mid_number, n - 1)):
        with pytest.raises(CircuitFileError, match=rf"^t.bnn:{line}: the last line .* truncated"):
            parse_bnn(cut, "t.bnn")
    with pytest.warns(CircuitFileWarning, match=rf"t.bnn:{n}: .*truncated.*read as it is"):
        c = parse_bnn(text[:-1], "t.bnn", lenient=True)
    assert c == parse_bnn(text, "t.bnn")  # lenient: read as the authors' loader would
    parse_bnn(text + "   ", "t.bnn")  # blanks after the last newline are not a line
    parse_bnn("size 2\r\nex 0 1 1\r\n", "t.bnn")


def test_byte_order_mark_is_ignored(tmp_path):
    path = tmp_path / "bom.bnn"
    path.write_bytes(b"\xef\xbb\xbfsize 2\nex 0 1 1\n")
    assert read_bnn(path).n_synapses == 1
    assert parse_bnn("\ufeffsize 2\n").n_neurons == 2


@pytest.mark.parametrize(
    "text",
    [
        "size 3\n" + "x" * 100_000 + " 1 2\n",
        "size 3\nex 0 1 " + "9" * 100_000 + "\n",
        "size 3\nex 0 1 " + "w" * 100_000 + "\n",
        "size 3\nex 0 1 1 " + "2 " * 50_000 + "\n",
        "size 3\nex 0 1 " + "1" * 100_000,
    ],
)
def test_error_lines_quoting_a_huge_line_are_cut(text):
    with pytest.raises(CircuitFileError) as info:
        parse_bnn(text, "long.bnn")
    message = str(info.value)
    assert len(message) < 300 and "\n" not in message
    assert message.startswith("long.bnn:2: ")


# --- native .json reader -----------------------------------------------------------------------


def _native(neurons, synapses):
    return json.dumps(
        {"format": "wormjax-circuit", "version": 1, "neurons": neurons, "synapses": synapses}
    )


_TWO = [{"name": "a"}, {"name": "b"}]


@pytest.mark.parametrize(
    "text, match",
    [
        (_native([{"name": "a", "cm": float("nan")}], []), r"neurons\[0\].cm: nan is not a finite"),
        (_native([{"name": "a", "cm": 1e39}], []), r"neurons\[0\].cm: 1e\+39 overflows float32"),
        (
            _native([{"name": "a", "vleak_mv": "x"}], []),
            r"neurons\[0\].vleak_mv: expected a number",
        ),
        (_native([{"name": 7}], []), r"neurons\[0\].name: expected a string"),
        (
            _native(_TWO, [{"pre": "a", "post": "b", "kind": "excitatory", "w": float("inf")}]),
            r"synapses\[0\].w: inf is not a finite",
        ),
        (
            _native(_TWO, [{"pre": "a", "post": "b", "kind": "excitatory", "w": True}]),
            r"synapses\[0\].w: expected a number",
        ),
        (
            _native(_TWO, [{"pre": ["a"], "post": "b", "kind": "excitatory", "w": 1}]),
            r"synapses\[0\]: pre names unknown neuron",
        ),
        (_native(5, []), r"'neurons' must be a list, got int"),
        (_native(_TWO, {"a": 1}), r"'synapses' must be a list, got dict"),
        (_native([{"name": "a", "trainable": "w"}], []), r"trainable: expected a list"),
        ("[" * 100_000 + "]" * 100_000, "nested too deeply"),
    ],
)
def test_native_reader_refuses_bad_values(tmp_path, text, match):
    path = tmp_path / "c.json"
    path.write_text(text)
    with pytest.raises(CircuitFileError, match=match) as info:
        read_circuit_json(path)
    assert str(info.value).startswith(str(path))


def test_native_reader_bounds_the_sizes(tmp_path, monkeypatch):
    monkeypatch.setattr(native_module, "MAX_NEURONS", 1)
    path = tmp_path / "c.json"
    path.write_text(_native(_TWO, []))
    with pytest.raises(CircuitFileError, match="'neurons' has 2 entries; .* at most 1"):
        read_circuit_json(path)


# --- writers name the file asked for, never their temporary file -------------------------------


def test_write_errors_name_the_target(tmp_path):
    c = read_bnn(authors_file("opt_1.bnn"))
    folder = tmp_path / "d"
    folder.mkdir()
    for write in (
        lambda p: write_bnn(c, p),
        lambda p: write_circuit_json(c, p),
        lambda p: write_csv_table(p, ["a"], [[1.0]]),
        lambda p: atomic_write_text(p, "x"),
    ):
        with pytest.raises(IsADirectoryError) as info:
            write(folder)
        assert info.value.filename == str(folder)
        with pytest.raises(FileNotFoundError) as info:
            write(tmp_path / "missing" / "x.bnn")
        assert info.value.filename == str(tmp_path / "missing" / "x.bnn")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["d"]  # no .tmp left behind


def test_shipped_networks_still_load_strictly():
    with warnings.catch_warnings():
        warnings.simplefilter("error", CircuitFileWarning)
        for name in ("opt_1", "npark", "npark_opt", "noopt"):
            read_bnn(authors_file(f"{name}.bnn"))


# --- fuzz: mutated copies of the shipped networks through the reader and the command line ------


def _mutants(n: int) -> list[bytes]:
    """The fuzz's own cases (``benchmarks/bad_input.py`` draws a fresh set without them)."""
    bases = [authors_file(f"{b}.bnn").read_bytes() for b in SUITE_BASES]
    return mutated_files(n, bases, SUITE_SEED)


def _main(args: list[str]) -> tuple[int, str, str]:
    """``wormjax ARGS`` in-process: ``(status, stdout, stderr)``; any exception fails the test."""
    import contextlib
    import io

    from wormjax.cli import main

    out, err = io.StringIO(), io.StringIO()

    def show(message, category, filename, lineno, file=None, line=None):  # as on a terminal
        err.write(warnings.formatwarning(message, category, filename, lineno))

    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        with warnings.catch_warnings():
            warnings.showwarning = show
            status = main(args)
    assert time.perf_counter() - t0 < 30, f"{args}: took {time.perf_counter() - t0:.0f} s"
    return status, out.getvalue(), err.getvalue()


def _assert_clean(status: int, err: str, args) -> None:
    """Exit 0, or exit 2 with exactly one non-empty stderr line that is the error."""
    assert status in (0, 2), (args, status, err)
    if status == 2:
        lines = [x for x in err.splitlines() if x.strip()]
        assert len(lines) == 1 and lines[0].startswith("wormjax: error: "), (args, err)
        assert len(lines[0]) < 1000 and "Traceback" not in err
    assert "Traceback" not in err


def _finite_circuit(c) -> bool:
    numbers = [x for n in c.neurons for x in (n.cm, n.gleak, n.vleak_mv, n.clamp_mv or 0.0)]
    numbers += [s.w for s in c.synapses]
    return all(abs(x) <= 3.4028234663852886e38 for x in numbers) and c.n_neurons <= MAX_NEURONS


@pytest.fixture(scope="module")
def mutants(tmp_path_factory):
    """400 mutated files (seeded) and which of them load: ``(paths, [(path, lenient), ...])``."""
    folder = tmp_path_factory.mktemp("mutants")
    paths, loaded = [], []
    for k, data in enumerate(_mutants(400)):
        path = folder / f"m{k}.bnn"
        path.write_bytes(data)
        paths.append(path)
        for lenient in (False, True):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", CircuitFileWarning)
                    read_bnn(path, lenient=lenient)
            except CircuitFileError:
                continue
            loaded.append((path, lenient))
    return paths, loaded


def test_fuzz_reader_and_info(mutants):
    """400 mutated files through the reader (both modes) and ``bnn info`` in-process, 3 as
    subprocesses: a clean one-line error or a finite circuit, never a traceback, a hang or a
    value the simulator would hold as inf or NaN."""
    import subprocess
    import sys

    paths, _ = mutants
    outcomes = set()
    for k, path in enumerate(paths):
        data = path.read_bytes()
        for lenient in (False, True):
            t0 = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", CircuitFileWarning)
                    c = read_bnn(path, lenient=lenient)
            except CircuitFileError as exc:
                assert str(exc).startswith(str(path)) and "\n" not in str(exc)
                assert len(str(exc)) < 1000
                outcomes.add(("error", lenient))
            else:
                assert _finite_circuit(c)
                if not data.endswith((b"\n", b"\r")) and data.strip():
                    assert lenient  # strict mode refuses a file cut short
                outcomes.add(("loaded", lenient))
            assert time.perf_counter() - t0 < 5
        args = ["bnn", "info", str(path)] + (["--lenient"] if k % 2 else [])
        status, out, err = _main(args)
        _assert_clean(status, err, args)
        if status == 0:
            assert "neurons:" in out
    assert len(outcomes) == 4  # both modes both loaded and refused some
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "wormjax", "bnn", "info", str(paths[k])],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in (0, 1, 2)
    ]
    for p in procs:
        err = p.communicate(timeout=60)[1]
        _assert_clean(p.returncode, err, p.args)


@pytest.mark.slow
def test_fuzz_park(mutants, tmp_path):
    """20 of the mutated files that load through ``bnn park`` in-process (some 25 s: most are new
    circuit structures, each compiled): a finite cost or a clean one-line error."""
    _, loaded = mutants
    statuses = []
    for path, lenient in loaded[::2][:20]:
        args = ["bnn", "park", str(path), "--out", str(tmp_path / "p.csv")]
        args += ["--lenient"] if lenient else []
        status, out, err = _main(args)
        _assert_clean(status, err, args)
        if status == 0:
            cost = float(out.strip().splitlines()[-1].removeprefix("cost="))
            assert np.isfinite(cost)
        statuses.append(status)
    assert 0 in statuses and 2 in statuses  # both outcomes were exercised


# --- command-line arguments, configs, results ----------------------------------------------------

CONFIG = Path(__file__).parent.parent / "experiments" / "legacy_parking.toml"


@pytest.mark.parametrize(
    "args, match",
    [
        (
            ["analyze", "operators", "--trials", "0"],
            "argument --trials: must be in 1..1,024, got 0",
        ),
        (["analyze", "operators", "--trials", "-1"], "argument --trials: must be in 1.."),
        (["analyze", "operators", "--steps", "-5"], "argument --steps: must be in 301.."),
        (["analyze", "operators", "--steps", "0"], "argument --steps: must be in 301.."),
        (["analyze", "operators", "--seed", str(2**64)], "argument --seed: must be in"),
        (["analyze", "bifurcation", "--weights", "nan"], "argument --weights: must be a finite"),
        (["analyze", "bifurcation", "--weights", "-1"], "argument --weights: must be >= 0"),
        (["analyze", "pathways", "opt_1", "--max-length", "0"], "argument --max-length"),
        (["plot", "traces", "opt_1", "--out", "x.png", "--steps", "-3"], "argument --steps"),
        (["bnn", "simulate", "opt_1", "--steps", "abc", "--out", "x.csv"], "expected an integer"),
        (
            ["bnn", "simulate", "opt_1", "--steps", "1", "--out", "x.csv", "--unfolds", "0"],
            "unfolds",
        ),
        (["evaluate", str(CONFIG), "--params", "x.npy", "--scenes", "0"], "argument --scenes"),
        (["render", "r", "--every", "0"], "argument --every"),
        (["bnn", "simulate", "opt_1", "--steps", "999999", "--out", "x.csv"], "the table would"),
    ],
)
def test_bad_numeric_arguments_are_one_line(args, match, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = _main(args)
    _assert_clean(status, err, args)
    assert status == 2 and match in err and out == ""
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "sets, match",
    [
        (["memetic.max_rounds=0"], "'memetic.max_rounds' must be >= 1, got 0"),
        (["evosax.max_rounds=-2"], "'evosax.max_rounds' must be >= 1"),
        (["gradient.steps=0"], "'gradient.steps' must be >= 1"),
        (["gradient.truncate_steps=-1"], "'gradient.truncate_steps' must be >= 0"),
        (["experiment.max_seconds=-5"], "'experiment.max_seconds' must be >= 0"),
        (["experiment.max_seconds=nan"], "'experiment.max_seconds' must be a finite number"),
        (["memetic.step_size=inf"], "'memetic.step_size' must be a finite number"),
        (["memetic.min_step_size=0"], "min_step_size must be > 0"),
        (["checkpoint.keep=0"], "'checkpoint.keep' must be >= 1, got 0"),
        (["experiment.max_rounds=-1"], "'experiment.max_rounds' must be >= 0"),
    ],
)
def test_nonsense_config_values_are_refused(sets, match, tmp_path):
    from wormjax.experiments.config import ConfigError, load_config

    with pytest.raises(ConfigError, match=re.escape(match)) as info:
        load_config(CONFIG, sets)
    assert str(info.value).startswith(str(CONFIG))
    out = tmp_path / "run"
    args = ["run", str(CONFIG), "--out", str(out)] + [x for s in sets for x in ("--set", s)]
    status, _, err = _main(args)
    _assert_clean(status, err, args)
    assert status == 2 and match in err and not out.exists()


def test_empty_bom_and_binary_configs(tmp_path):
    from wormjax.experiments.config import ConfigError, load_config

    for text in (b"", b"# nothing but a comment\n"):
        (tmp_path / "e.toml").write_bytes(text)
        with pytest.raises(ConfigError, match=r"e.toml: the config file is empty"):
            load_config(tmp_path / "e.toml")
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + CONFIG.read_bytes())
    assert load_config(tmp_path / "bom.toml") == load_config(CONFIG)
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe[x]\n")
    with pytest.raises(ConfigError, match=r"bin.toml: not UTF-8"):
        load_config(tmp_path / "bin.toml")
    status, _, err = _main(["run", str(tmp_path / "e.toml"), "--out", str(tmp_path / "r")])
    assert status == 2 and "empty" in err and not (tmp_path / "r").exists()


def _every_weight(value: str, tmp_path) -> Path:
    lines = authors_file("opt_1.bnn").read_text().splitlines()
    kinds = ("ex", "inh", "gj")
    text = [" ".join(x.split()[:3] + [value]) if x.split()[:1] in ([k] for k in kinds) else x
            for x in lines]  # fmt: skip
    path = tmp_path / f"w{value}.bnn"
    path.write_text("\n".join(text) + "\n")
    return path


def test_overflowing_network_is_an_error_naming_it(tmp_path):
    path = _every_weight("3e38", tmp_path)  # finite in float32, but the dynamics overflow
    status, out, err = _main(["bnn", "park", str(path), "--out", str(tmp_path / "p.csv")])
    _assert_clean(status, err, path)
    assert status == 2 and f"{path}: closed-loop cost nan: not finite" in err
    assert not (tmp_path / "p.csv").exists()
    args = ["bnn", "simulate", str(path), "--steps", "50", "--out", str(tmp_path / "s.csv")]
    status, out, err = _main(args)
    assert status == 2 and f"{path}: potentials (step, neuron): not finite" in err
    path = _every_weight("1e39", tmp_path)  # not even a float32: refused where it is read
    status, out, err = _main(["bnn", "info", str(path)])
    assert status == 2 and f"{path}:" in err and "overflows float32" in err


def test_lenient_error_is_one_line_and_success_shows_warnings(tmp_path):
    bad = tmp_path / "bad.bnn"
    bad.write_text("size 3\nbogus\nex 0 1 1\nex 0 1 1e39\n")  # loads, but has no park binding
    status, out, err = _main(["bnn", "park", str(bad), "--lenient", "--out", "p.csv"])
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert "park binding" in err and "after 2 --lenient warning(s), not shown" in err
    status, out, err = _main(["bnn", "info", str(bad), "--lenient"])
    assert status == 0 and "neurons: 3" in out
    assert [x.split(":")[3] for x in err.strip().splitlines()] == ["2", "4"]


def test_out_errors_name_the_file_asked_for(tmp_path):
    folder = tmp_path / "d"
    folder.mkdir()
    status, _, err = _main(["bnn", "park", "opt_1", "--out", str(folder)])
    assert status == 2 and err.strip() == f"wormjax: error: {folder}: is a folder; give a file name"
    status, _, err = _main(["bnn", "convert", "opt_1", str(tmp_path / "no" / "x.bnn")])
    assert status == 2 and f"{tmp_path / 'no' / 'x.bnn'}: " in err and ".tmp" not in err


def test_evaluate_json_stdout_holds_only_its_output(tmp_path):
    """MuJoCo's MJX prints ``Failed to import warp`` on stdout when it is imported: kept off."""
    import subprocess
    import sys

    config = CONFIG.parent / "cartpole.toml"
    args = ["evaluate", str(config), "--params", str(tmp_path / "none.npy"), "--json"]
    r = subprocess.run(
        [sys.executable, "-m", "wormjax", *args], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and "none.npy" in r.stderr


def test_evaluate_refuses_a_non_finite_vector_and_result(tmp_path):
    from wormjax.cli.run import _check_finite_result

    params = tmp_path / "p.npy"
    np.save(params, np.array([0.5, np.nan, 1e39]))
    args = ["evaluate", str(CONFIG.parent / "cartpole.toml"), "--params", str(params), "--json"]
    status, out, err = _main(args)
    _assert_clean(status, err, args)
    assert status == 2 and out == ""
    assert f"{params}: parameter 1 of 3 (nan) is not a finite number" in err
    _check_finite_result({"rate": 0.5, "ci": [np.float32(0.1), 0.9], "none": None}, "x")
    with pytest.raises(Exception, match=r"x: ci\[1\] is nan \(not finite\)"):
        _check_finite_result({"rate": 0.5, "ci": [0.1, np.float32("nan")]}, "x")


def test_run_whose_every_rollout_diverges_is_an_error_naming_the_network(tmp_path):
    lines = authors_file("opt_1.bnn").read_text().splitlines()
    big = [" ".join(x.split()[:2] + ["3e38"]) if x.startswith("const ") else x for x in lines]
    network = tmp_path / "big_const.bnn"  # weights are searched in [0, 2]; the constants stay
    network.write_text("\n".join(big) + "\n")
    out = tmp_path / "run"
    sets = ["memetic.pop_size=4", "memetic.local_steps=1", "memetic.max_rounds=1"]
    sets += ["output.plots=false", "output.progress=false", f"task.network={network}"]
    args = ["run", str(CONFIG), "--out", str(out)] + [x for s in sets for x in ("--set", s)]
    status, _, err = _main(args)
    _assert_clean(status, err, args)
    assert status == 2 and f"every rollout of {network} diverged" in err
    summary = json.loads((out / "summary.json").read_text())  # valid JSON: no Infinity
    assert summary["best_cost"] is None
