"""Dev-seed listing of the failures of the grasp_holds design (docs/mjx_arm.md): the shipped 5-edge
vector carried over to it, the 14 hold synapses at weight W (1: the operators' default), on 200
C-engine scenes of development seeds 558 and 559; one line per episode that failed (commands out
of order or cube not placed): A's range (m) and bearing (rad) about the base's origin and the
first tick each command neuron was active (None: never). Usage: python
experiments/results/mjx_arm/analysis/hold_failures.py W ; its output for 1 is hold_failures.txt."""

import sys

import numpy as np
from dev_seeds import hold_task

from wormjax.tasks.arm.controller import PRIMITIVES
from wormjax.tasks.arm.task import command_order_ok

task = hold_task(float(sys.argv[1]))
x = task.initial_vector()
names = task.controller.structure.names


def first(active):
    return int(active[0]) if active.size else None


for seed in (558, 559):
    scenes = task.test_scenes(200, seed)
    m, rec = task.episodes(x, scenes, "mujoco", record=True)
    counts = {"order": 0, "placed": 0}
    for i, v in enumerate(rec["v_mv"]):
        ok, placed = command_order_ok(task.controller, v), bool(m["success"][i])
        counts["order"] += ok
        counts["placed"] += placed
        if ok and placed:
            continue
        a = np.asarray(scenes.place_a[i])
        firsts = [first(np.flatnonzero(v[:, names.index(p)] > -40.0)) for p in PRIMITIVES]
        print(
            f"seed {seed} scene {i}: in order {ok}, placed {placed}, "
            f"{float(m['place_error_m'][i]):.3f} m from B, A range {np.hypot(a[0], a[1]):.3f} m "
            f"bearing {np.arctan2(a[1], a[0]):.2f} rad, first active ticks {firsts}"
        )
    print(f"seed {seed}: {counts['order']} of 200 in order, {counts['placed']} placed", flush=True)
