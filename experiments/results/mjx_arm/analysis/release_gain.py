"""Does a stricter ``t_at_b`` let go nearer B? (docs/mjx_arm.md, "On a GPU" and "release
point"): the shipped 5-edge vector carried over to the grasp_holds design (hold synapses' w
``--hold-w``, default the operators' 1), with the w of the ten inhibitory synapses from B's servo
neurons to ``t_at_b`` (an error to B means not arrived) scaled by each K, on 200 C-engine scenes
of the **training** stream of seed ``--train-seed`` (default 7; K is chosen there), and with
``--dev`` on development seeds 558 and 559 too. Prints placed and in-order rates per K. With
``--noise-std S`` each K's vector is perturbed ``--draws`` times (seed ``--noise-seed``) by
Gaussian noise of standard deviation S on every chemical synapse's ``w``, ``mu`` (mV) and
``sigma`` (/mV) and every gap junction's ``w`` (``w`` kept >= 0), and each draw is reported.

    python experiments/results/mjx_arm/analysis/release_gain.py --hold-w 4 1 1.5 2 3 [--dev]

Its output is release_gain.txt."""

import argparse
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from dev_seeds import c_engine_rates, hold_task

from wormjax.tasks.arm.calibration import release_synapses
from wormjax.tasks.arm.scenes import draw_scenes, scene_key
from wormjax.tasks.arm.task import _ranges, episode_outcomes

p = argparse.ArgumentParser()
p.add_argument("gains", nargs="+", type=float)
p.add_argument("--hold-w", type=float, default=1.0)
p.add_argument("--train-seed", type=int, default=7)
p.add_argument("--scenes", type=int, default=200)
p.add_argument("--dev", action="store_true")
p.add_argument("--noise-std", type=float, default=0.0)
p.add_argument("--draws", type=int, default=3)
p.add_argument("--noise-seed", type=int, default=0)
args = p.parse_args()

base = hold_task(args.hold_w)
idx = release_synapses(base.controller)  # the ten b_<joint><sign> -| t_at_b synapses
train = draw_scenes(
    scene_key(args.train_seed, "train"), args.scenes, _ranges(base.env.ranges.workspace_m, "train")
)
rng = np.random.default_rng(args.noise_seed)


def variants(params):
    """``params`` as it is, or its ``--draws`` perturbed copies (``--noise-std``)."""
    if args.noise_std <= 0:
        yield "", params
        return
    for d in range(args.draws):
        noisy = {
            f: getattr(params, f) + args.noise_std * rng.standard_normal(getattr(params, f).shape)
            for f in ("w", "mu_mv", "sigma_per_mv", "gap_w")
        }
        noisy["w"] = np.maximum(noisy["w"], 0.0)
        noisy["gap_w"] = np.maximum(noisy["gap_w"], 0.0)
        out = dataclasses.replace(params, **{f: v.astype(np.float32) for f, v in noisy.items()})
        yield f", noise {args.noise_std} draw {d}", out


for k, (label, params) in (
    (k, v)
    for k in args.gains
    for v in variants(dataclasses.replace(base.base, w=base.base.w.at[idx].multiply(k)))
):
    task = dataclasses.replace(base, base=jax.tree.map(jnp.asarray, params))
    x = task.initial_vector()
    m, ok = episode_outcomes(task, x, train, "mujoco")
    order = np.mean(ok)
    print(
        f"hold w {args.hold_w}, t_at_b gain {k}{label}: training seed {args.train_seed}: placed "
        f"{np.mean(m['success']):.3f}, in order {order:.3f}, mean place error "
        f"{np.mean(m['place_error_m']) * 1000:.1f} mm",
        flush=True,
    )
    if args.dev:
        for seed, placed, order in c_engine_rates(task, x):
            print(
                f"    development seed {seed}: placed {placed:.3f}, in order {order:.3f}",
                flush=True,
            )
