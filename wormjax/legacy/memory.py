"""How much memory a compiled legacy rollout needs, from XLA's own accounting.

:func:`rollout_memory` compiles :func:`wormjax.legacy.park_rollout` for a horizon and a population
size and reads the compiled executable's ``memory_analysis()`` (the figures XLA allocates for; on
the CPU ``Device.memory_stats()`` is empty, so this is the measure that works everywhere). Without a
recorded trajectory the working memory (``temp_bytes``) and the output do not depend on the horizon:
the scan carries the state, not its history. The arguments grow with it only through the
precomputed schedule (a few bytes a step: clocks and flags).
"""

from __future__ import annotations

import jax

from wormjax.legacy.park import park_rollout, park_schedule

__all__ = ["rollout_memory"]


def rollout_memory(task, n_steps: int, batch: int = 1, record: bool = False) -> dict[str, int]:
    """Compiled memory of one rollout call, bytes.

    Args:
        task: A :class:`wormjax.experiments.tasks.LegacyParkingTask` (network, trace).
        n_steps: Horizon, ticks.
        batch: Particles (parameters on trailing axes); 1: one particle.
        record: Also return the per-step trajectory.

    Returns:
        ``temp_bytes``, ``output_bytes``, ``argument_bytes`` (and their sum, ``total_bytes``).
    """
    schedule = park_schedule(task.trace, n_steps=n_steps)
    params = task.params
    if batch > 1:
        params = jax.tree.map(lambda x: jax.numpy.repeat(x[:, None], batch, axis=1), params)
    fn = jax.jit(lambda p, s: park_rollout(task.structure, p, s, record=record))
    m = fn.lower(params, schedule).compile().memory_analysis()
    out = {
        "temp_bytes": int(m.temp_size_in_bytes),
        "output_bytes": int(m.output_size_in_bytes),
        "argument_bytes": int(m.argument_size_in_bytes),
    }
    out["total_bytes"] = sum(out.values())
    return out
