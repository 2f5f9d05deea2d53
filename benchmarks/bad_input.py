"""Bad input through the command line (issue 21's "what must be shown"): a fresh set of mutated
``.bnn`` files through ``wormjax bnn info`` and ``wormjax bnn park`` as real subprocesses.

The files are made from every ``.bnn`` file the repository ships (``git ls-files '*.bnn'``) by
``wormjax.io.mutate`` (line deletions and duplications, truncations, byte flips, non-numeric,
huge, NaN and negative tokens, keyword swaps, huge ``size`` values, a UTF-8 byte-order mark, very
long lines, huge weights), one to three mutations each, drawn with ``--seed`` (default 343; the
test suite's fuzz draws its cases from 6 of the files with seed 21, refused here), keeping only
files that differ from each other and from the suite's 400 cases, plus a directory and a missing
path, in a temporary folder. Every file goes through ``bnn info FILE`` and a random
``--park`` of them through ``bnn park FILE --out CSV``, ``--jobs`` commands at a time, each killed
after ``--timeout`` seconds. For each run: exit status, wall time, non-empty stderr lines, whether
stdout or stderr holds ``Traceback``, whether an exit-0 run printed a non-finite number (``nan`` /
``inf`` in its output or its cost, or in the park CSV beyond the reset row's NaN inputs that
the authors' format has) and peak memory (``/usr/bin/time -v``'s
maximum resident set size where that exists, else ``os.wait4``'s ``ru_maxrss``).

Outcomes: ``hang`` (timed out), ``traceback``, ``exit0_non_finite``, ``load`` (exit 0, a finite
result), ``clean_error`` (exit 2, exactly one non-empty stderr line), ``other``. The issue's goals:
no hang and every command under the timeout, no traceback, no exit-0 non-finite, and the peak
memory of ``bnn info`` under 500 MB for every input under 1 MB. Prints a summary and appends one
JSON line to ``--out``; exits 1 if a goal is missed.

Usage: python benchmarks/bad_input.py [--files 343] [--park 100] [--seed 343] [--jobs 2]
       [--timeout 45] [--out benchmarks/results.jsonl] [--keep DIR]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import os
import platform
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from records import append_record, non_negative_int, positive_int

from wormjax.data import authors_file
from wormjax.io.mutate import SUITE_BASES, SUITE_SEED, iter_mutants, mutants

ROOT = Path(__file__).resolve().parents[1]
SUITE_CASES = 400
"""How many mutated files ``tests/test_bad_input.py``'s fuzz draws (none of them is used here)."""
RSS_LIMIT_MB = 500.0
SMALL_INPUT_BYTES = 1_000_000
TIME_V = "/usr/bin/time"
NON_FINITE = re.compile(rb"(?<![A-Za-z0-9_])[-+]?(nan|inf|infinity)(?![A-Za-z0-9_])", re.I)
OUTCOMES = ("clean_error", "load", "hang", "traceback", "exit0_non_finite", "other")

_live: set[subprocess.Popen] = set()
_live_lock = threading.Lock()


@dataclass
class Run:
    """One command's measurements."""

    command: str
    file: str
    input_bytes: int
    status: int | None  # None: killed at the timeout
    wall_s: float
    rss_mb: float
    stderr_lines: int
    traceback: bool
    non_finite: bool
    finite_result: bool
    first_stderr: str

    @property
    def outcome(self) -> str:
        if self.status is None:
            return "hang"
        if self.traceback:
            return "traceback"
        if self.status == 0 and self.non_finite:
            return "exit0_non_finite"
        if self.status == 0 and self.finite_result:
            return "load"
        if self.status == 2 and self.stderr_lines == 1:
            return "clean_error"
        return "other"


def shipped_networks() -> list[Path]:
    """Every ``.bnn`` file git tracks (the package's authors' files if git cannot tell)."""
    try:
        names = subprocess.run(
            ["git", "ls-files", "*.bnn"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        names = []
    paths = [ROOT / n for n in names if (ROOT / n).is_file()]
    return paths or sorted((ROOT / "wormjax" / "data" / "authors").glob("*.bnn"))


def fresh_mutants(n: int, bases: list[Path], seed: int) -> list[bytes]:
    """``n`` distinct mutated files of ``bases``, none of them one of the test suite's cases."""
    suite = [authors_file(f"{b}.bnn").read_bytes() for b in SUITE_BASES]
    seen = set(mutants(SUITE_CASES, suite, SUITE_SEED))
    out = []
    for data in iter_mutants([p.read_bytes() for p in bases], seed):
        if len(out) == n:
            break
        if data not in seen:
            seen.add(data)
            out.append(data)
    return out


def make_inputs(folder: Path, n: int, seed: int, bases: list[Path]) -> list[Path]:
    """``n`` inputs in ``folder``: ``n - 2`` mutated files, a directory and a missing path."""
    specials = min(n, 2)
    paths = []
    for k, data in enumerate(fresh_mutants(n - specials, bases, seed)):
        path = folder / f"m{k:03d}.bnn"
        path.write_bytes(data)
        paths.append(path)
    if specials >= 1:
        (folder / "a_folder.bnn").mkdir()
        paths.append(folder / "a_folder.bnn")
    if specials >= 2:
        paths.append(folder / "missing.bnn")
    return paths


def _kill(proc: subprocess.Popen, group: bool) -> None:
    """SIGKILL ``proc``'s children (``/usr/bin/time`` then reports the peak memory of the command
    it ran), or with ``group`` (or no child found) its whole process group."""
    try:
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    except OSError:
        children = []
    try:
        if group or not children:
            os.killpg(proc.pid, signal.SIGKILL)
        for child in children:
            os.kill(int(child), signal.SIGKILL)
    except ProcessLookupError:
        pass


def _wait(proc: subprocess.Popen, timeout: float) -> tuple[int | None, float]:
    """Reap ``proc``, killed at ``timeout`` s (its group 5 s later if still there): ``(exit
    status or None if killed, ru_maxrss in MB)``."""
    deadline = time.monotonic() + timeout
    killed = False
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() >= deadline and not killed:
            _kill(proc, group=False)
            killed = True
        elif killed and time.monotonic() >= deadline + 5:
            _kill(proc, group=True)
        time.sleep(0.02)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return (None if killed else proc.returncode), usage.ru_maxrss / 1024.0


def _csv_non_finite(path: Path) -> bool:
    """Whether a ``bnn park`` CSV holds a cell that is not a finite number, the reset row's forced
    inputs (``in_*`` columns of row 0) aside: the authors' format has NaN there (no input is
    computed at reset; ``legacy_parking.loop``'s table)."""
    lines = path.read_text().splitlines()
    reset_inputs = {k for k, name in enumerate(lines[0].split(",")) if name.startswith("in_")}
    for row, line in enumerate(lines[1:]):
        for k, cell in enumerate(line.split(",")):
            try:
                finite = math.isfinite(float(cell))
            except ValueError:
                return True
            if not finite and not (row == 0 and k in reset_inputs):
                return True
    return False


def run_one(command: str, path: Path, scratch: Path, timeout: float) -> Run:
    """``wormjax bnn COMMAND PATH`` as a subprocess, measured."""
    args = [sys.executable, "-m", "wormjax", "bnn", command, str(path)]
    csv = scratch / f"{path.stem}.{command}.csv"
    rss_file = scratch / f"{path.stem}.{command}.time"
    if command == "park":
        args += ["--out", str(csv)]
    if os.access(TIME_V, os.X_OK):
        args = [TIME_V, "-v", "-o", str(rss_file), *args]
    with tempfile.TemporaryFile(dir=scratch) as out, tempfile.TemporaryFile(dir=scratch) as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            args, stdin=subprocess.DEVNULL, stdout=out, stderr=err, start_new_session=True
        )
        with _live_lock:
            _live.add(proc)
        try:
            status, rss_mb = _wait(proc, timeout)
        finally:
            with _live_lock:
                _live.discard(proc)
        wall = time.perf_counter() - t0
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    if rss_file.exists():
        found = re.search(r"Maximum resident set size \(kbytes\): (\d+)", rss_file.read_text())
        rss_mb = int(found.group(1)) / 1024.0 if found else rss_mb
        rss_file.unlink()
    lines = [x for x in stderr.decode(errors="replace").splitlines() if x.strip()]
    non_finite = bool(NON_FINITE.search(stdout))
    finite_result = False
    if status == 0 and command == "info":
        finite_result = b"neurons:" in stdout
    elif status == 0:
        last = stdout.decode(errors="replace").strip().splitlines()[-1:] or [""]
        try:
            cost = float(last[0].removeprefix("cost="))
        except ValueError:
            cost = math.nan  # no cost line: not a result
        else:
            non_finite |= not math.isfinite(cost)
        finite_result = math.isfinite(cost)
        if csv.exists():
            non_finite |= _csv_non_finite(csv)
    csv.unlink(missing_ok=True)
    return Run(
        command=command,
        file=path.name,
        input_bytes=path.stat().st_size if path.is_file() else 0,
        status=status,
        wall_s=wall,
        rss_mb=rss_mb,
        stderr_lines=len(lines),
        traceback=b"Traceback" in stdout or b"Traceback" in stderr,
        non_finite=non_finite,
        finite_result=finite_result,
        first_stderr=lines[0][:200] if lines else "",
    )


def summarise(runs: list[Run]) -> dict:
    """Outcome counts, the largest wall time and peak memory (MB) of ``runs``."""
    counts = {k: sum(r.outcome == k for r in runs) for k in OUTCOMES}
    slowest = max(runs, key=lambda r: r.wall_s, default=None)
    return {
        "runs": len(runs),
        **counts,
        "max_wall_s": round(slowest.wall_s, 2) if slowest else None,
        "slowest": slowest.file if slowest else None,
        "max_rss_mb": round(max((r.rss_mb for r in runs), default=0.0), 1),
    }


def _machine() -> tuple[str, str]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"cpu:{platform.machine()} ({os.cpu_count()} cores)", cpu


def _commit() -> str | None:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                           text=True, check=True)  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return None
    return r.stdout.strip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", type=positive_int, default=343, help="inputs through bnn info")
    parser.add_argument("--park", type=non_negative_int, default=100, help="of them through park")
    parser.add_argument("--seed", type=non_negative_int, default=343, help="mutations' seed")
    parser.add_argument("--jobs", type=positive_int, default=2, help="commands at a time")
    parser.add_argument("--timeout", type=positive_int, default=45, help="seconds a command")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results.jsonl")))
    parser.add_argument("--keep", metavar="DIR", help="also copy the inputs to DIR (for a look)")
    args = parser.parse_args()
    if args.seed == SUITE_SEED:
        parser.error(f"--seed {SUITE_SEED} is the test suite's fuzz seed; take another")
    if args.park > args.files:
        parser.error(f"--park {args.park} is more than --files {args.files}")
    bases = shipped_networks()
    device, cpu = _machine()
    load_start = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="wormjax_bad_input_") as tmp:
        folder, scratch = Path(tmp) / "inputs", Path(tmp) / "scratch"
        folder.mkdir()
        scratch.mkdir()
        inputs = make_inputs(folder, args.files, args.seed, bases)
        if args.keep:
            shutil.copytree(folder, args.keep, dirs_exist_ok=True)
        rng = random.Random(args.seed + 1)
        jobs = [("info", p) for p in inputs] + [("park", p) for p in rng.sample(inputs, args.park)]
        rng.shuffle(jobs)  # park and info side by side, as a user's mixed work would be
        print(f"{len(inputs)} inputs from {len(bases)} shipped files (seed {args.seed}); "
              f"{len(jobs)} commands, {args.jobs} at a time", flush=True)  # fmt: skip
        runs: list[Run] = []
        t0 = time.perf_counter()
        try:
            with ThreadPoolExecutor(args.jobs) as pool:
                futures = [pool.submit(run_one, c, p, scratch, args.timeout) for c, p in jobs]
                for k, future in enumerate(futures, 1):
                    runs.append(future.result())
                    if k % 50 == 0 or k == len(futures):
                        print(f"  {k}/{len(futures)} done, {time.perf_counter() - t0:.0f} s",
                              flush=True)  # fmt: skip
        except BaseException:
            with _live_lock:
                for proc in _live:
                    _kill(proc, group=True)
            raise
        total_s = time.perf_counter() - t0
    info = [r for r in runs if r.command == "info"]
    park = [r for r in runs if r.command == "park"]
    small = [r.rss_mb for r in info if r.input_bytes < SMALL_INPUT_BYTES]
    max_small_rss = round(max(small, default=0.0), 1)
    bad = [r for r in runs if r.outcome in ("hang", "traceback", "exit0_non_finite", "other")]
    goals = {
        "no_hang_each_under_timeout": all(r.status is not None for r in runs)
        and max(r.wall_s for r in runs) < args.timeout,
        "no_traceback": not any(r.traceback for r in runs),
        "no_exit0_non_finite": not any(r.outcome == "exit0_non_finite" for r in runs),
        "info_rss_under_500mb_for_inputs_under_1mb": max_small_rss < RSS_LIMIT_MB,
    }
    command = f"python benchmarks/bad_input.py --files {args.files} --park {args.park} "
    command += f"--seed {args.seed}"
    command += f" --jobs {args.jobs}" if args.jobs != 2 else ""
    command += f" --timeout {args.timeout}" if args.timeout != 45 else ""
    record = {
        "benchmark": "bad_input",
        "device": device,
        "cpu": cpu,
        "python": platform.python_version(),
        "jax": importlib.metadata.version("jax"),
        "numpy": importlib.metadata.version("numpy"),
        "wormjax_commit": _commit(),
        "seed": args.seed,
        "date": time.strftime("%Y-%m-%d"),
        "command": command,
        "files": len(inputs),
        "park_files": len(park),
        "jobs": args.jobs,
        "timeout_s": args.timeout,
        "bases": [str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else p.name for p in bases],
        "rss_method": "/usr/bin/time -v" if os.access(TIME_V, os.X_OK) else "os.wait4 ru_maxrss",
        "largest_input_bytes": max(r.input_bytes for r in info),
        "load_avg_1min": [round(load_start, 2), round(os.getloadavg()[0], 2)],
        "total_s": round(total_s, 1),
        "info": summarise(info),
        "park": summarise(park),
        "max_info_rss_mb_inputs_under_1mb": max_small_rss,
        "goals": goals,
        "pass": all(goals.values()),
        "defects": [
            {
                "command": r.command,
                "file": r.file,
                "outcome": r.outcome,
                "status": r.status,
                "wall_s": round(r.wall_s, 2),
                "stderr": r.first_stderr,
            }
            for r in bad[:20]
        ],
    }
    print(f"{'':6} {'runs':>5} " + " ".join(f"{k:>16}" for k in OUTCOMES) + "   max wall  max RSS")
    for name in ("info", "park"):
        s = record[name]
        print(f"{name:6} {s['runs']:>5} " + " ".join(f"{s[k]:>16}" for k in OUTCOMES)
              + f"   {s['max_wall_s'] or 0:6.1f} s {s['max_rss_mb']:6.0f} MB")  # fmt: skip
    print(f"bnn info peak RSS, inputs under 1 MB: {max_small_rss:.0f} MB "
          f"(largest input {record['largest_input_bytes']:,} bytes); {total_s:.0f} s in all")  # fmt: skip
    for goal, ok in goals.items():
        print(f"  {'pass' if ok else 'FAIL'}  {goal}")
    for d in record["defects"]:
        print(f"  defect: {d}")
    append_record(args.out, record)
    print(f"appended to {args.out}")
    return 0 if record["pass"] else 1


if __name__ == "__main__":
    sys.exit(main())
