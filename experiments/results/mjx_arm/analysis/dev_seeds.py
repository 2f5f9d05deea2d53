"""The development seeds' C-engine figures the dev scripts here print (imported from their folder)."""

import numpy as np

from wormjax.tasks.arm.task import command_order_ok

DEV_SEEDS = (558, 559)
"""The development seeds: chosen on, never reported as held out."""


def c_engine_rates(task, x, scenes: int = 200):
    """``(seed, placed, in order)`` for each of :data:`DEV_SEEDS`: the fractions of ``scenes``
    C-engine test-stream scenes where ``task``'s vector ``x`` placed the cube and ran its commands
    in the designed order."""
    for seed in DEV_SEEDS:
        m, rec = task.episodes(x, task.test_scenes(scenes, seed), "mujoco", record=True)
        order = np.mean([command_order_ok(task.controller, v) for v in rec["v_mv"]])
        yield seed, float(np.mean(m["success"])), float(order)
