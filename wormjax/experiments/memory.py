"""How much memory a compiled rollout needs, from XLA's own accounting.

:func:`compiled_memory` reads a compiled executable's ``memory_analysis()`` (the figures XLA
allocates for; on the CPU ``Device.memory_stats()`` is empty, so this is the measure that works
everywhere). :func:`rollout_memory` applies it to the legacy closed loop
(:func:`wormjax.tasks.legacy_parking.park_rollout`) and :func:`mjx_rollout_memory` to the MJX rover's closed loop,
for a horizon and a batch. Without a recorded trajectory the working memory (``temp_bytes``) and the
output do not depend on the horizon: the scan carries the state, not its history. The legacy loop's
arguments grow with it only through the precomputed schedule (a few bytes a step: clocks and flags).
"""

from __future__ import annotations

import jax

from wormjax.tasks.legacy_parking.loop import park_rollout
from wormjax.tasks.legacy_parking.schedule import park_schedule

__all__ = ["compiled_memory", "rollout_memory", "mjx_rollout_memory"]


def compiled_memory(fn, *args, run: bool = False) -> dict[str, int]:
    """``temp_bytes``, ``output_bytes``, ``argument_bytes`` and their sum ``total_bytes`` of
    ``jax.jit(fn)`` compiled for ``args``; with ``run`` the executable is also called once on
    ``args`` (so that a device's own memory statistics see it)."""
    compiled = jax.jit(fn).lower(*args).compile()
    if run:
        jax.block_until_ready(compiled(*args))
    m = compiled.memory_analysis()
    out = {
        "temp_bytes": int(m.temp_size_in_bytes),
        "output_bytes": int(m.output_size_in_bytes),
        "argument_bytes": int(m.argument_size_in_bytes),
    }
    out["total_bytes"] = sum(out.values())
    return out


def rollout_memory(
    task, n_steps: int, batch: int = 1, record: bool = False, run: bool = False
) -> dict[str, int]:
    """Compiled memory of one rollout call, bytes.

    Args:
        task: A :class:`wormjax.tasks.legacy_parking.task.LegacyParkingTask` (network, trace).
        n_steps: Horizon, ticks.
        batch: Particles (parameters on trailing axes); 1: one particle.
        record: Also return the per-step trajectory.
        run: Also call the rollout once (see :func:`compiled_memory`).

    Returns:
        As :func:`compiled_memory`.
    """
    schedule = park_schedule(task.trace, n_steps=n_steps)
    params = task.params
    if batch > 1:
        params = jax.tree.map(lambda x: jax.numpy.repeat(x[:, None], batch, axis=1), params)
    return compiled_memory(
        lambda p, s: park_rollout(task.structure, p, s, record=record), params, schedule, run=run
    )


def mjx_rollout_memory(
    ticks: int, batch: int = 1, record: bool = False, run: bool = False
) -> dict[str, int]:
    """Compiled memory of the MJX rover's closed loop (the parking controller on the street of
    :mod:`wormjax.tasks.rover`, design weights, training scenes of seed 0) for ``ticks`` control
    ticks of ``batch`` scenes (vmapped), bytes; ``record`` also returns the per-tick poses,
    observations, actions and potentials; ``run`` as in :func:`compiled_memory`."""
    from wormjax.tasks.rover.task import RoverParkingTask

    task = RoverParkingTask.build(scenes=batch, ticks=ticks)
    x = task.initial_vector()

    def closed_loop(scenes):
        def one(scene):
            rec = (lambda s, v, o, a: (s.pose, o, a, v)) if record else None
            out = task._episode(task.env, x, scene, ticks, record=rec)
            return (out.state.pose, out.record) if record else out.state.pose

        return jax.vmap(one)(scenes)

    return compiled_memory(closed_loop, task.scenes, run=run)
