"""Per-scene numbers of the shipped controllers on the code at sys.argv[1] (a checkout): JSON to stdout."""
import json
import os
import sys

root = sys.argv[1]
sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in getattr(type(f), "__module__", "")]
sys.path.insert(0, root)
os.chdir(root)
import jax  # noqa: E402 (after the checkout is on sys.path)
import jax.numpy as jnp  # noqa: E402 (after the checkout is on sys.path)
import numpy as np  # noqa: E402 (after the checkout is on sys.path)

import wormjax  # noqa: E402 (after the checkout is on sys.path)

assert wormjax.__file__.startswith(root), wormjax.__file__
from wormjax.experiments.config import load_config  # noqa: E402 (after the checkout is on sys.path)
from wormjax.experiments.runner import build_task  # noqa: E402 (after the checkout is on sys.path)

new = os.path.isdir(os.path.join(root, "wormjax", "tasks"))
out = {"root": root, "wormjax": wormjax.__file__}
what = sys.argv[2:] or ["legacy", "parking", "arm"]
if "legacy" in what:
    if new:
        from wormjax.tasks.legacy_parking.task import load_legacy_task as lt
        task = lt("docs/results/legacy_parking_best.bnn")
    else:
        from wormjax.experiments.tasks import LegacyParkingTask
        from wormjax.legacy import read_trace

        from wormjax.data import robot_trace_path
        from wormjax.io import load_circuit
        task = LegacyParkingTask.build(load_circuit("docs/results/legacy_parking_best.bnn"), read_trace(robot_trace_path()))
    out["legacy_best_cost"] = float(task.cost(task.initial_vector()))
if "parking" in what:
    cfg = load_config("experiments/mjx_parking.toml")
    task = build_task(cfg)
    x = jnp.asarray(np.load("experiments/results/mjx_parking/best.npy"), task.params.w.dtype)
    keys = jax.random.split(jax.random.key(7), 30)
    m = {k: np.asarray(v).tolist() for k, v in task.evaluator("parking")(x, keys).items()}
    out["parking"] = m
if "arm" in what:
    from wormjax.experiments.schedule import stage_configs
    cfg = stage_configs("experiments/mjx_arm.toml")[-1][1]
    task = build_task(cfg)
    if new:
        from wormjax.tasks.arm.task import arm_closed_loop
    else:
        from wormjax.experiments.mjx_arm import arm_closed_loop
    full = np.load("experiments/results/mjx_arm/best.npy")
    x = task.stage_vector(full)
    params = task._params(jnp.asarray(x, task.base.w.dtype))
    sim = task.simulator("mjx")
    keys = jax.random.split(jax.random.key(7), 3)
    m = jax.jit(jax.vmap(lambda k: sim.metrics(arm_closed_loop(task.controller, params, sim, k, task.ticks))))(keys)
    out["arm"] = {k: np.asarray(v).tolist() for k, v in m.items()}
print(json.dumps(out))
