"""What the command groups share: the one-line error, the parser and its checked argument types,
network loading, the authors' arithmetic, warning formatting and the multi-host start-up."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import platform
import sys
from collections.abc import Callable
from typing import NoReturn

__all__ = [
    "AUTHORS_ARITHMETIC_XLA_FLAG",
    "MAX_STEPS",
    "_CliError",
    "_Parser",
    "_check_finite",
    "_float_arg",
    "_int_arg",
    "_quiet_mjx_import",
    "_seed_arg",
    "_add_network_args",
    "_figure",
    "_format_warning",
    "_load",
    "_load_any",
    "_load_network",
    "_start_distributed",
    "_use_authors_arithmetic",
]

AUTHORS_ARITHMETIC_XLA_FLAG = "--xla_cpu_max_isa=AVX"
"""XLA flag that keeps the CPU backend from contracting a*b+c into FMA (the authors' arithmetic)."""


MAX_STEPS = 1_000_000
"""Most 10 ms ticks a command simulates (``--steps``): 10,000 s, and a bounded memory."""


class _CliError(Exception):
    """An error reported as one line on stderr."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr (exit status 2), like every
    other error of the command line."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("wormjax").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"wormjax: error: {where}{message} (see: {self.prog} --help)\n")


def _int_arg(low: int, high: int | None = None, why: str = "") -> Callable[[str], int]:
    """An argparse ``type``: an integer in [``low``, ``high``]; ``why`` explains the lower bound."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text[:40]!r}") from None
        if value < low or (high is not None and value > high):
            allowed = f">= {low:,}" if high is None else f"in {low:,}..{high:,}"
            raise argparse.ArgumentTypeError(
                f"must be {allowed}{f' ({why})' if why else ''}, got {value}"
            )
        return value

    parse.__name__ = "integer"
    return parse


def _seed_arg(text: str) -> int:
    """An argparse ``type``: a seed (an integer that fits int64, what ``jax.random.key`` takes)."""
    return _int_arg(-(2**63), 2**63 - 1)(text)


def _float_arg(low: float | None = None) -> Callable[[str], float]:
    """An argparse ``type``: a finite float, at least ``low`` where given."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text[:40]!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text[:40]!r}")
        if low is not None and value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low:g}, got {value:g}")
        return value

    parse.__name__ = "number"
    return parse


def _check_finite(value, what: str) -> None:
    """Raise a :class:`_CliError` (``what`` names the network and the quantity) unless every
    entry of ``value`` is finite: a rollout that overflowed float32 is an error, never a NaN
    result."""
    import numpy as np

    array = np.asarray(value, dtype=np.float64)
    if not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0]
        where = f" (first at index {tuple(int(i) for i in bad)})" if array.ndim else ""
        raise _CliError(
            f"{what}: not finite{where}; the simulation overflowed float32 (the network's "
            "weights, capacitances or constants are too large)"
        )


def _quiet_mjx_import() -> None:
    """Import MuJoCo's MJX, dropping the lines it prints on stdout about its optional warp
    backend (stdout must hold only a command's own output, e.g. ``evaluate --json``); anything
    else it prints goes to stderr."""
    buffer = io.StringIO()
    try:
        with contextlib.redirect_stdout(buffer):
            import mujoco.mjx  # noqa: F401
    except ImportError:
        pass
    kept = [
        line
        for line in buffer.getvalue().splitlines()
        if line.strip()
        and not line.startswith(("Failed to import warp", "Failed to import mujoco_warp"))
    ]
    for line in kept:
        print(line, file=sys.stderr)


def _use_authors_arithmetic() -> None:
    """Disable FMA contraction in XLA's CPU backend, before JAX is first used."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_max_isa" in flags or platform.machine().lower() not in ("x86_64", "amd64"):
        return
    os.environ["XLA_FLAGS"] = (flags + " " + AUTHORS_ARITHMETIC_XLA_FLAG).strip()


def _add_network_args(p: argparse.ArgumentParser, file_arg: bool = True) -> None:
    """The ``FILE`` argument (unless ``file_arg`` is false) and ``--lenient`` of a command that
    loads a network."""
    if file_arg:
        p.add_argument("file", metavar="FILE", help=".bnn/.json path or shipped network name")
    p.add_argument(
        "--lenient",
        action="store_true",
        help="skip bad lines with a warning, keep the first duplicate (authors' loader)",
    )


def _load_network(spec: str, lenient: bool):
    from wormjax.data import AUTHORS_NETWORKS, resolve_network
    from wormjax.io import load_circuit

    path = resolve_network(spec)
    if not path.exists():
        raise _CliError(
            f"{spec}: no such file, and not a shipped network ({', '.join(AUTHORS_NETWORKS)})"
        )
    return load_circuit(path, lenient=lenient)


def _load(args: argparse.Namespace):
    return _load_network(args.file, args.lenient)


def _load_any(spec: str, lenient: bool = False, park: bool = False):
    """A circuit from a network file, a shipped name, or a task description (.toml)."""
    if spec.lower().endswith(".toml"):
        from wormjax.design import TaskError, build_circuit, load_task

        try:
            circuit = build_circuit(load_task(spec))
        except TaskError as exc:
            raise _CliError(str(exc)) from None
    else:
        circuit = _load_network(spec, lenient)
    if park:
        from wormjax.tasks.legacy_parking import bind_park

        try:
            circuit = bind_park(circuit)
        except ValueError as exc:
            raise _CliError(str(exc)) from None
    return circuit


def _figure(make) -> None:
    try:
        make()
    except ValueError as exc:
        raise _CliError(str(exc)) from None


def _start_distributed() -> None:
    """``jax.distributed.initialize`` from ``JAX_COORDINATOR_ADDRESS`` (host:port of process 0),
    ``JAX_NUM_PROCESSES`` and ``JAX_PROCESS_ID``, with gloo collectives between CPU processes."""
    import jax

    env = {
        k: os.environ.get(k)
        for k in ("JAX_COORDINATOR_ADDRESS", "JAX_NUM_PROCESSES", "JAX_PROCESS_ID")
    }
    missing = [k for k, v in env.items() if not v]
    if missing:
        raise _CliError(f"WORMJAX_DISTRIBUTED=1 needs {', '.join(missing)}")
    try:
        count, index = int(env["JAX_NUM_PROCESSES"]), int(env["JAX_PROCESS_ID"])
    except ValueError:
        raise _CliError("JAX_NUM_PROCESSES and JAX_PROCESS_ID must be integers") from None
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(
        env["JAX_COORDINATOR_ADDRESS"], num_processes=count, process_id=index
    )


def _format_warning(message, category, filename, lineno, line=None) -> str:
    return f"wormjax: warning: {message}\n"
