"""Dev-seed check of the upper interneurons and commands (docs/mjx_arm.md): for each vector given
(a whole vector of the plain design, carried over to the grasp_holds design at the default hold
weight, or one of that design), on 10 surrogate scenes of development seed 558, each trigger's and
command's peak potential (median over the scenes, mV) and the first tick it is above -40 mV in
the first scene. Usage: python experiments/results/mjx_arm/analysis/trigger_peaks.py VECTOR.npy... ;
its output for stages/5-edge/best.npy and runs/arm14-holdtrig/best.npy (the trigger stage again,
README) is trigger_peaks.txt."""

import sys

import numpy as np

from wormjax.tasks.arm.controller import PRIMITIVES, TRIGGERS
from wormjax.tasks.arm.task import MjxArmTask

for path in sys.argv[1:]:
    t = MjxArmTask.build("kinematic", scenes=1, base=np.load(path), grasp_holds=True)
    names = t.controller.structure.names
    _, rec = t.episodes(t.initial_vector(), t.test_scenes(10, 558), "surrogate", record=True)
    for p in TRIGGERS + PRIMITIVES:
        v = rec["v_mv"][..., names.index(p)]
        first = np.flatnonzero(v[0] > -40.0)
        print(
            f"{path}: {p} peaks at {np.median(v.max(1)):.1f} mV (median), first above -40 mV in "
            f"scene 0 at tick {int(first[0]) if first.size else None}"
        )
