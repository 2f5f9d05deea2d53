"""Dev-seed check of the design with ``grasp`` holding the joints (``task.grasp_holds``,
docs/mjx_arm.md): the shipped 5-edge vector, not retrained, carried over to that design
(:meth:`wormjax.tasks.arm.task.MjxArmTask.carry_over`) with the 14 added inhibitory synapses at
each given weight (1 is the operators' default; 0 is the plain design), on 200 C-engine scenes
of development seeds 558 and 559. Usage: python
experiments/results/mjx_arm/analysis/grasp_hold.py W... ; its output for 0 1 2 4 is
grasp_hold.txt."""

import dataclasses
import sys

import numpy as np

from wormjax.tasks.arm.task import MjxArmTask, command_order_ok

task = MjxArmTask.build(
    "kinematic",
    scenes=1,
    base=np.load("experiments/results/mjx_arm/stages/5-edge/best.npy"),
    grasp_holds=True,
)
added = len(task.controller.circuit.synapses) - 14  # the hold synapses come last
assert all(task.controller.circuit.neurons[s.pre].name == "grasp"
           for s in task.controller.circuit.synapses[added:])  # fmt: skip
for w in map(float, sys.argv[1:]):
    base = dataclasses.replace(task.base, w=task.base.w.at[-14:].set(w))  # chemical, added last
    t = dataclasses.replace(task, base=base)
    x = t.initial_vector()
    for seed in (558, 559):
        m, rec = t.episodes(x, t.test_scenes(200, seed), "mujoco", record=True)
        order = np.mean([command_order_ok(t.controller, v) for v in rec["v_mv"]])
        print(
            f"hold synapses' w {w}, seed {seed}: placed {m['success'].mean():.3f}, in order {order:.3f}",
            flush=True,
        )
