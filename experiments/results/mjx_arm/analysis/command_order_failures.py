"""Dev-seed analysis of the arm's failures (docs/mjx_arm.md, "What the remaining failures are"): per
episode, which command neurons never became active or were out of order. Usage (from the repo
root): python experiments/results/mjx_arm/analysis/command_order_failures.py VECTOR.npy SIMULATOR
SEED... ; its output for the 3-wide vector is command_order_failures.txt."""
import collections
import sys

import numpy as np

from wormjax.tasks.arm.controller import PRIMITIVES
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok

full = np.load(sys.argv[1])
task = MjxArmTask.build("kinematic", scenes=1, base=full)
x = task.initial_vector()
names = task.controller.structure.names
for seed in map(int, sys.argv[3:]):
    scenes = task.test_scenes(200, seed)
    m, rec = task.episodes(x, scenes, sys.argv[2], record=True)
    cats = collections.Counter()
    for i, v in enumerate(rec["v_mv"]):
        firsts = []
        for p in PRIMITIVES:
            a = np.flatnonzero(v[:, names.index(p)] > -40.0)
            firsts.append(int(a[0]) if a.size else None)
        ok = command_order_ok(task.controller, v)
        s = bool(m["success"][i])
        if not ok:
            missing = [p for p, f in zip(PRIMITIVES, firsts) if f is None]
            key = "missing " + ",".join(missing) if missing else "order " + str(firsts)
        else:
            key = "order ok"
        cats[(key if not ok else "ok", s)] += 1
        if not ok and len([c for c in cats if not c[0]=="ok"]) < 30:
            print(seed, i, "success", s, firsts, "err", round(float(m["place_error_m"][i]),3))
    print(seed, sorted(cats.items(), key=lambda kv: -kv[1]))
