"""Graceful interrupts of a run (``wormjax run``): SIGINT or SIGTERM asks the run to stop after
the step in flight and its checkpoint (:func:`graceful_interrupts`, :class:`Interrupt`,
:class:`RunInterrupted`); during a compile the process ends at once with the signal's own status; a
run that stopped before its first round leaves nothing behind (:func:`remove_unstarted_run`)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from wormjax.optim.sharding import is_writer

__all__ = ["RunInterrupted", "Interrupt", "graceful_interrupts", "remove_unstarted_run"]


class RunInterrupted(Exception):
    """A run stopped by SIGINT or SIGTERM; its checkpoint and metrics are written up to ``steps``.

    Attributes:
        signum: The signal (``signal.SIGINT`` or ``signal.SIGTERM``).
        run_dir: The run folder.
        steps: Rounds and steps of every stage so far (the checkpoint's number).
    """

    def __init__(self, signum: int, run_dir: Path, steps: int) -> None:
        self.signum, self.run_dir, self.steps = signum, Path(run_dir), steps
        super().__init__(
            f"{run_dir}: interrupted by {signal.Signals(signum).name} after {steps} round(s) or "
            "step(s); checkpoint and metrics written"
        )


class Interrupt:
    """Whether (and by which signal) a run was asked to stop: set by the handlers that
    :func:`graceful_interrupts` installs, read by the run's loop between and during steps."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._handler: Callable | None = None
        self._previous: dict[int, Any] = {}

    def __bool__(self) -> bool:
        return self.signum is not None

    @contextlib.contextmanager
    def at_once(self) -> Iterator[None]:
        """While inside (a compile, which a Python handler cannot interrupt), SIGINT and SIGTERM
        end the process at once, with the signal's own status (130 / 143 in a shell)."""
        if self._handler is None:
            yield
            return
        for s in _SIGNALS:
            signal.signal(s, signal.SIG_DFL)
        try:
            yield
        finally:
            if self._handler is not None:
                for s in _SIGNALS:
                    signal.signal(s, self._handler)

    def release(self) -> None:
        """Give the signals their previous handlers back (for a run that cannot stop
        gracefully: several processes)."""
        if self._handler is not None:
            for s, h in self._previous.items():
                signal.signal(s, h)
            self._handler = None


_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def graceful_interrupts() -> Iterator[Interrupt]:
    """Catch SIGINT and SIGTERM while inside, for :func:`run_experiment`'s ``stop``: the first
    asks the run to stop after checkpointing; a second ends the process at once. The previous
    handlers come back on leaving. Outside the main thread nothing is installed; under
    ``jax.distributed`` (the processes could disagree on the step they stop at)
    :func:`run_experiment` gives the handlers back. JAX is not touched here (``experiment.devices``
    may still have to ask XLA for host devices)."""
    stop = Interrupt()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return

    def handler(signum: int, frame: Any) -> None:
        if stop.signum is not None:  # the second: at once, with the signal's status
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
        stop.signum = signum

    stop._previous = {s: signal.signal(s, handler) for s in _SIGNALS}
    stop._handler = handler
    try:
        yield stop
    finally:
        for s, h in stop._previous.items():
            signal.signal(s, h)


def remove_unstarted_run(run_dir: Path, created: bool) -> bool:
    """Remove what a run's start wrote in ``run_dir`` if no round ran (no checkpoint, no metrics
    row): ``config.toml``, ``environment.json``, ``schedule.toml`` and its overrides, empty
    ``metrics.jsonl`` and ``checkpoints/``, the same in stage folders, and the folder itself if
    ``created`` (it did not exist before). Anything else is left. Returns whether it removed.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir() or not is_writer():  # of several processes, process 0 wrote it
        return False
    for metrics in run_dir.rglob("metrics.jsonl"):
        if metrics.stat().st_size:
            return False
    for ckpt in run_dir.rglob("checkpoints"):
        if ckpt.is_dir() and any(p.name.isdigit() for p in ckpt.iterdir()):
            return False
    made = {"config.toml", "environment.json", "metrics.jsonl", "schedule.toml"}
    made.add("schedule_overrides.txt")

    def clean(folder: Path) -> None:
        for path in folder.iterdir():
            if path.is_dir() and path.name == "checkpoints":
                shutil.rmtree(path, ignore_errors=True)
            elif path.is_dir():
                clean(path)
                if not any(path.iterdir()):
                    path.rmdir()
            elif path.name in made:
                path.unlink()

    clean(run_dir)
    if created and not any(run_dir.iterdir()):
        run_dir.rmdir()
    return True
