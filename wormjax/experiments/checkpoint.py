"""Atomic checkpoints of a run with orbax.

A checkpoint is a pytree of arrays (the complete optimiser state, the best parameters, the round, the
phase) saved under ``RUN/checkpoints/<step>``. orbax writes each checkpoint into a temporary folder and
renames it when complete, so a process killed mid-write (even with SIGKILL) leaves the previous complete
checkpoints readable; :func:`latest_step` ignores unfinished ones. PRNG keys are stored as their raw
key data and rebuilt on restore.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jax
import numpy as np
import orbax.checkpoint as ocp

__all__ = ["Checkpoints"]


def _is_key(x: Any) -> bool:
    return isinstance(x, jax.Array) and jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


class Checkpoints:
    """Save and restore run checkpoints in ``folder`` (a thin, synchronous orbax wrapper)."""

    def __init__(self, folder: str | Path, keep: int = 3) -> None:
        self.folder = Path(folder).absolute()
        options = ocp.CheckpointManagerOptions(
            max_to_keep=keep,
            create=True,
            enable_async_checkpointing=False,
            cleanup_tmp_directories=True,
        )
        self._manager = ocp.CheckpointManager(self.folder, options=options)

    def save(self, step: int, tree: Any) -> None:
        """Save ``tree`` (arrays, PRNG keys and Python scalars) as checkpoint ``step``; a step that
        is already saved is left as it is (the runner saves the same state again at the end)."""
        if step in self._manager.all_steps():
            return
        raw = jax.tree_util.tree_map(
            lambda x: np.asarray(jax.random.key_data(x)) if _is_key(x) else np.asarray(x), tree
        )
        self._manager.save(step, args=ocp.args.StandardSave(raw), force=True)
        self._manager.wait_until_finished()

    def latest_step(self) -> int | None:
        """The newest complete checkpoint, or None."""
        self._manager.reload()
        return self._manager.latest_step()

    def restore(self, template: Any, step: int | None = None) -> Any:
        """Restore checkpoint ``step`` (default: the latest) into the structure of ``template``."""
        step = self.latest_step() if step is None else step
        if step is None:
            raise FileNotFoundError(f"{self.folder}: no complete checkpoint to resume from")
        keys = jax.tree_util.tree_map(_is_key, template)
        abstract = jax.tree_util.tree_map(
            lambda x: np.asarray(jax.random.key_data(x)) if _is_key(x) else np.asarray(x), template
        )
        raw = self._manager.restore(step, args=ocp.args.StandardRestore(abstract))
        return jax.tree_util.tree_map(
            lambda r, t, k: (
                jax.random.wrap_key_data(r, impl=jax.random.key_impl(t))
                if k
                else jax.numpy.asarray(r, dtype=np.asarray(t).dtype)
            ),
            raw,
            template,
            keys,
        )

    def close(self) -> None:
        self._manager.close()
