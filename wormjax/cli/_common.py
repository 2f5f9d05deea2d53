"""What the command groups share: the one-line error, network loading, the authors' arithmetic,
warning formatting and the multi-host start-up."""

from __future__ import annotations

import argparse
import os
import platform

__all__ = [
    "AUTHORS_ARITHMETIC_XLA_FLAG",
    "_CliError",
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


class _CliError(Exception):
    """An error reported as one line on stderr."""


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
