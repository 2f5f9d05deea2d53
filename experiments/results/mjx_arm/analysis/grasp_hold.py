"""Dev-seed check of the design with ``grasp`` holding the joints (``task.grasp_holds``,
docs/mjx_arm.md): the shipped 5-edge vector, not retrained, carried over to that design
(:meth:`wormjax.tasks.arm.task.MjxArmTask.carry_over`) with the 14 added inhibitory synapses at
each given weight (1 is the operators' default; 0 is the plain design), on 200 C-engine scenes
of development seeds 558 and 559. Usage: python
experiments/results/mjx_arm/analysis/grasp_hold.py [--vector PATH] W... ; its output for 0 1 2 4 is
grasp_hold.txt; with ``--vector experiments/results/mjx_arm/mjx_gpu_stage/best.npy 1 2`` (the MJX
stage's vector instead of the edge vector) grasp_hold_mjx.txt."""

import sys

from dev_seeds import EDGE_VECTOR, c_engine_rates, hold_task

args = sys.argv[1:]
vector = EDGE_VECTOR
if args[:1] == ["--vector"]:
    vector, args = args[1], args[2:]
for w in map(float, args):
    t = hold_task(w, vector)
    x = t.initial_vector()
    for seed, placed, order in c_engine_rates(t, x):
        print(
            f"hold synapses' w {w}, seed {seed}: placed {placed:.3f}, in order {order:.3f}",
            flush=True,
        )
