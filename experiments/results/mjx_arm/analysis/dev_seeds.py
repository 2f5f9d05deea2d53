"""The development seeds' C-engine figures the dev scripts here print (imported from their folder)."""

import numpy as np

from wormjax.tasks.arm.task import episode_outcomes

DEV_SEEDS = (558, 559)
"""The development seeds: chosen on, never reported as held out."""


def c_engine_rates(task, x, scenes: int = 200):
    """``(seed, placed, in order)`` for each of :data:`DEV_SEEDS`: the fractions of ``scenes``
    C-engine test-stream scenes where ``task``'s vector ``x`` placed the cube and ran its commands
    in the designed order."""
    for seed in DEV_SEEDS:
        m, order = episode_outcomes(task, x, task.test_scenes(scenes, seed), "mujoco")
        yield seed, float(np.mean(m["success"])), float(np.mean(order))


EDGE_VECTOR = "experiments/results/mjx_arm/stages/5-edge/best.npy"
"""The shipped edge stage's whole vector (plain design), relative to the repository root."""


def hold_task(hold_w: float | None = None, vector: str = EDGE_VECTOR):
    """The edge vector (or the plain-design ``vector``, a path from the repository root) carried
    over to the ``grasp_holds`` design (a kinematic-stage task on one training scene; its stage
    vector is every weight), the 14 hold synapses (the last chemical synapses) at ``hold_w``
    (None: the operators' default, 1)."""
    import dataclasses

    from wormjax.tasks.arm.task import MjxArmTask

    task = MjxArmTask.build("kinematic", scenes=1, base=np.load(vector), grasp_holds=True)
    synapses = task.controller.circuit.synapses
    assert all(task.controller.circuit.neurons[s.pre].name == "grasp" for s in synapses[-14:])
    if hold_w is None:
        return task
    return dataclasses.replace(
        task, base=dataclasses.replace(task.base, w=task.base.w.at[-14:].set(hold_w))
    )
