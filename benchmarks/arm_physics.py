"""Bare physics speed of the arm's MJCF models, side by side in one run (issue 19, item 3).

Models: ``box_contacts`` (``robots/cyton_arm/arm_box_contacts.xml``: box fingers, palm and cube;
box-box and box-plane contacts; MuJoCo's default solver iterations) and ``pads``
(``robots/cyton_arm/arm.xml``: pad spheres, the cube on corner spheres, 4 Newton iterations). Both
have a 5 ms timestep, two physics steps a 10 ms control tick. Each scene starts at the arm's rest
pose with the cube at A and holds a constant control (the rest targets): bare ``mjx.step``, nothing
else, ``lax.scan`` over ticks, under ``jit``.

Batching (``--impl``): ``vmap`` (one step of every scene at once: the GPU's way) or ``map``
(``lax.map``, the scenes one after another: on a CPU MJX's vmapped kinematics of this deep chain is
about 100 times slower than one scene at a time, see docs/mjx_arm.md); ``both`` times each. The C
engine (``mujoco.rollout``, ``--threads`` threads) is timed on the same models.

Prints one line a (model, impl, batch) and appends JSON lines (``benchmark``: ``arm_physics``,
``model``, ``impl``, ``batch``, ``sim_s_per_wall_s``, ``physics_steps_per_s``, the ratio of pads to
box_contacts at the same impl and batch, device, versions) to ``--out``.

Usage: python benchmarks/arm_physics.py --batch 4096 --ticks 100 [--impl vmap|map|both]
"""

from __future__ import annotations

import argparse
import sys
import time

import jax
import jax.numpy as jnp
import mujoco
import mujoco.rollout
import numpy as np
from mujoco import mjx
from records import append_record, positive_int
from timing import best_of

from wormjax.envs.mjcf import robots_dir

MODELS = {"box_contacts": "arm_box_contacts.xml", "pads": "arm.xml"}
# Candidate solver settings of the pads model (``--models``), each overriding ``MjModel.opt`` fields
# of arm.xml, the control period unchanged (10 ms): the line-search iterations arm.xml had until
# 2026-12-24 (8), 2 Newton iterations, or one 10 ms physics step a tick (the contacts' 10 ms solref is
# then raised to 2 timesteps by MuJoCo's refsafe).
VARIANTS = {
    "pads_ls8": ("pads", {"ls_iterations": 8}),
    "pads_it2": ("pads", {"iterations": 2}),
    "pads_dt10": ("pads", {"timestep": 0.01}),
}
CTRL_DT_S = 0.01


def load(name: str) -> mujoco.MjModel:
    """The model ``name`` (a key of ``MODELS`` or ``VARIANTS``) as an ``MjModel``."""
    base, overrides = VARIANTS.get(name, (name, {}))
    m = mujoco.MjModel.from_xml_path(str(robots_dir() / "cyton_arm" / MODELS[base]))
    for field, value in overrides.items():
        setattr(m.opt, field, value)
    return m


def _start(m: mujoco.MjModel) -> mujoco.MjData:
    """The rest pose with the cube at A: the model's qpos0 and ctrl at the actuators' targets."""
    from wormjax.tasks.arm.env import home_target
    from wormjax.tasks.arm.kinematics import OPEN_M, ArmConfig

    d = mujoco.MjData(m)
    home = np.asarray(home_target(ArmConfig()))
    d.qpos[:8] = home
    d.qpos[8] = OPEN_M
    d.ctrl[:] = home
    mujoco.mj_forward(m, d)
    return d


def _mjx_run(m: mujoco.MjModel, batch: int, ticks: int, impl: str):
    substeps = int(round(CTRL_DT_S / m.opt.timestep))
    mx = mjx.put_model(m)
    d0 = mjx.put_data(m, _start(m))

    def one(d):
        def tick(d, _):
            return jax.lax.fori_loop(0, substeps, lambda _, x: mjx.step(mx, x), d), None

        return jax.lax.scan(tick, d, None, ticks)[0].qpos

    batched = jax.tree.map(lambda a: jnp.broadcast_to(a, (batch,) + jnp.shape(a)), d0)
    fn = jax.jit(jax.vmap(one) if impl == "vmap" else (lambda ds: jax.lax.map(one, ds)))
    return (lambda: jax.block_until_ready(fn(batched))), substeps


def _c_run(m: mujoco.MjModel, batch: int, ticks: int, threads: int):
    substeps = int(round(CTRL_DT_S / m.opt.timestep))
    d = _start(m)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((batch, mujoco.mj_stateSize(m, full)))
    mujoco.mj_getState(m, d, state[0], full)
    state[:] = state[0]
    ctrl = np.broadcast_to(d.ctrl, (batch, ticks * substeps, m.nu)).copy()
    datas = [mujoco.MjData(m) for _ in range(max(threads, 1))]
    pool = mujoco.rollout.Rollout(nthread=threads)  # kept by the closure for the timed calls

    def run():
        return pool.rollout(m, datas, state, ctrl, nstep=ticks * substeps)

    return run, substeps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=positive_int, nargs="+", default=[256])
    parser.add_argument("--ticks", type=positive_int, default=100)
    parser.add_argument("--repeats", type=positive_int, default=2)
    parser.add_argument("--impl", choices=("vmap", "map", "both"), default="vmap")
    parser.add_argument("--c-engine", action="store_true", help="also time MuJoCo's C engine")
    parser.add_argument("--threads", type=int, default=0, help="C engine threads (0: one)")
    parser.add_argument(
        "--models",
        nargs="+",
        choices=(*MODELS, *VARIANTS),
        default=list(MODELS),
        help="models to time (box_contacts first, for the ratios)",
    )
    parser.add_argument("--out", default="benchmarks/results.jsonl")
    args = parser.parse_args()
    device = jax.devices()[0]
    impls = ("vmap", "map") if args.impl == "both" else (args.impl,)
    common = {
        "benchmark": "arm_physics",
        "ticks": args.ticks,
        "device": f"{device.platform}:{getattr(device, 'device_kind', '')}",
        "jax": jax.__version__,
        "mujoco": mujoco.__version__,
        "date": time.strftime("%Y-%m-%d"),
    }
    for batch in args.batch:
        runs = [(impl, name) for impl in impls for name in args.models]
        if args.c_engine:
            runs += [("c_engine", name) for name in args.models]
        rows = {}
        for impl, name in runs:
            m = load(name)
            if impl == "c_engine":
                run, substeps = _c_run(m, batch, args.ticks, args.threads)
            else:
                run, substeps = _mjx_run(m, batch, args.ticks, impl)
            _, first_s, best = best_of(run, args.repeats)
            sim_s = batch * args.ticks * CTRL_DT_S
            row = {
                **common,
                "model": name,
                "impl": impl,
                "batch": batch,
                "substeps": substeps,
                "iterations": int(m.opt.iterations),
                "ls_iterations": int(m.opt.ls_iterations),
                "timestep_s": float(m.opt.timestep),
                "seconds": best,
                "first_call_s": first_s,
                "sim_s_per_wall_s": sim_s / best,
                "physics_steps_per_s": batch * args.ticks * substeps / best,
            }
            rows[(impl, name)] = row
            if name != "box_contacts" and (impl, "box_contacts") in rows:
                row["ratio_to_box_contacts"] = (
                    row["sim_s_per_wall_s"] / rows[(impl, "box_contacts")]["sim_s_per_wall_s"]
                )
            ratio = (
                f", {row['ratio_to_box_contacts']:.2f}x box_contacts"
                if "ratio_to_box_contacts" in row
                else ""
            )
            print(
                f"{name:>12} {impl:>8} batch {batch:>6}: {row['sim_s_per_wall_s']:.4g} simulated s "
                f"per s ({row['physics_steps_per_s']:.4g} physics steps/s; first call "
                f"{first_s:.1f} s){ratio}; {common['device']}",
                flush=True,
            )
            append_record(args.out, row)
    print("records appended to", args.out, file=sys.stderr)


if __name__ == "__main__":
    main()
