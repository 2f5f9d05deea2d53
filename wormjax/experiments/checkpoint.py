"""Atomic checkpoints of a run with orbax.

A checkpoint is a pytree of arrays (the complete optimiser state, the best parameters, the round, the
phase) saved under ``RUN/checkpoints/<step>``. orbax writes each checkpoint into a temporary folder and
renames it when complete, so a process killed mid-write (even with SIGKILL) leaves the previous complete
checkpoints readable; :func:`latest_step` ignores unfinished ones. PRNG keys are stored as their raw
key data and rebuilt on restore.

Under ``jax.distributed`` only process 0 (the writer) touches the folder: every process takes part in
gathering a split state (:func:`wormjax.optim.sharding.host_value`), process 0 writes it, and on
restore process 0 reads the checkpoint and broadcasts it to the others.
"""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path
from typing import Any

import jax
import numpy as np
import orbax.checkpoint as ocp

from wormjax.optim.sharding import host_value, is_key, is_writer

__all__ = ["Checkpoints"]


class Checkpoints:
    """Save and restore run checkpoints in ``folder`` (a thin, synchronous orbax wrapper).

    Every process of a multi-process run makes one; only process 0's reads and writes files (see
    the module docstring), and every process must call :meth:`save` and :meth:`restore` alike."""

    def __init__(self, folder: str | Path, keep: int = 3) -> None:
        self.folder = Path(folder).absolute()
        self._writer = is_writer()
        self._manager = None
        if not self._writer:
            return
        self._set_aside_incomplete()
        alone = {}
        if jax.process_count() > 1:  # only this process saves: no barrier with the others
            self.folder.mkdir(parents=True, exist_ok=True)  # orbax's create=True would wait
            alone["multiprocessing_options"] = ocp.options.MultiprocessingOptions(
                primary_host=jax.process_index(), active_processes={jax.process_index()}
            )
        options = ocp.CheckpointManagerOptions(
            max_to_keep=keep,
            create=not alone,
            enable_async_checkpointing=False,
            cleanup_tmp_directories=True,
            **alone,
        )
        self._manager = ocp.CheckpointManager(self.folder, options=options)

    def _set_aside_incomplete(self) -> None:
        """Move step folders without readable orbax metadata (a write cut short) to ``incomplete/``."""
        if not self.folder.is_dir():
            return
        for path in self.folder.iterdir():
            if not (path.is_dir() and path.name.isdigit()):
                continue
            try:
                json.loads((path / "_CHECKPOINT_METADATA").read_text())
            except (OSError, ValueError):
                target = self.folder / "incomplete" / path.name
                target.parent.mkdir(exist_ok=True)
                shutil.rmtree(target, ignore_errors=True)
                path.rename(target)
                warnings.warn(f"{path}: incomplete checkpoint set aside to {target}", stacklevel=3)

    def save(self, step: int, tree: Any) -> None:
        """Save ``tree`` (arrays, PRNG keys and Python scalars) as checkpoint ``step``; a step that
        is already saved is left as it is (the runner saves the same state again at the end)."""
        raw = jax.tree_util.tree_map(host_value, tree)  # every process: may gather
        if not self._writer or step in self._manager.all_steps():
            return
        self._manager.save(step, args=ocp.args.StandardSave(raw), force=True)
        self._manager.wait_until_finished()

    def latest_step(self) -> int | None:
        """The newest complete checkpoint, or None (process 0 of several: the others have no
        view of the folder)."""
        if not self._writer:
            raise RuntimeError("latest_step: only process 0 reads the checkpoint folder")
        self._manager.reload()
        return self._manager.latest_step()

    def restore(self, template: Any, step: int | None = None) -> Any:
        """Restore checkpoint ``step`` into the structure of ``template``.

        Without ``step``: the newest checkpoint that reads back completely; one that does not (a
        write cut short by a crash that left a step folder behind) is skipped with a warning.
        """
        return self.restore_with_step(template, step)[1]

    def restore_with_step(self, template: Any, step: int | None = None) -> tuple[int | None, Any]:
        """``(the step restored, the tree)``, as :meth:`restore`; the step is None on a process
        other than the writer (it has no view of the folder)."""
        abstract = jax.tree_util.tree_map(host_value, template)
        step, raw = self._read(abstract, step) if self._writer else (None, abstract)
        if jax.process_count() > 1:  # process 0's checkpoint, to every process
            from jax.experimental import multihost_utils

            raw = multihost_utils.broadcast_one_to_all(raw)
        tree = jax.tree_util.tree_map(
            lambda r, a, t: (
                jax.random.wrap_key_data(np.asarray(r), impl=jax.random.key_impl(t))
                if is_key(t)
                else jax.numpy.asarray(r, dtype=a.dtype)
            ),
            raw,
            abstract,
            template,
        )
        return step, tree

    def _read(self, abstract: Any, step: int | None) -> tuple[int, Any]:
        self._manager.reload()
        steps = sorted(self._manager.all_steps(), reverse=True) if step is None else [step]
        raw = None
        for candidate in steps:
            try:
                raw = self._manager.restore(candidate, args=ocp.args.StandardRestore(abstract))
                step = candidate
                break
            except Exception as exc:  # noqa: BLE001 - any unreadable checkpoint is skipped
                warnings.warn(
                    f"{self.folder}/{candidate}: unreadable checkpoint skipped ({exc})",
                    stacklevel=2,
                )
        if raw is None:
            raise FileNotFoundError(f"{self.folder}: no complete checkpoint to resume from")
        return step, raw

    def close(self) -> None:
        if self._manager is not None:
            self._manager.close()
