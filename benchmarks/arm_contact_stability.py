"""The arm's C-engine stability against its contact settings: the shipped controller on test-stream
scenes of development seeds, on MuJoCo's C engine, with the model's contact solref, friction,
cone, solver iterations or timestep changed (``robots/cyton_arm/arm.xml`` stays as it is; each
variant edits the loaded ``MjModel``). Per variant: the success rate and the episodes whose cube
jumped more than 5 cm in one 10 ms tick (the integration of its free joint blew up: MuJoCo warns
"unstable simulation" and resets the state). Appends one JSON line a variant and seed to ``--out``.

Variants, joined by ``+``: ``base``; ``sr<ms>`` every geom's solref time constant; ``pad<ms>`` the
pads' and the cube box's (the grasp contacts); ``corner<ms>`` the cube's corner spheres'
(cube-table); ``pf<x10>`` the pads' and cube's sliding friction; ``ell`` elliptic cones;
``it<n>`` solver iterations (and line-search iterations, at least 8); ``dt25`` a 2.5 ms timestep
(four a 10 ms tick, twice the physics); ``cr<mm>`` the cube's corner spheres of that radius, moved
inwards so that they still reach the cube's faces (the shipped 3 mm, at 12 mm from the centre);
``euler`` / ``implicit`` / ``implicitfast`` the integrator.

    python benchmarks/arm_contact_stability.py --seeds 558 559 --scenes 200 --variants base sr20 pad20 dt25
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from records import append_record, positive_int

import wormjax.tasks.arm.env as E
from wormjax.controllers.base import circuit_policy
from wormjax.tasks.arm.episodes import run_episodes
from wormjax.tasks.arm.task import MjxArmTask, holds_design
from wormjax.tasks.evaluation import run_record

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "experiments" / "results" / "mjx_arm" / "contact_stability.jsonl"
JUMP_M = 0.05
"""A cube displacement in one tick above this (m) is a blown-up integration, not motion."""


def _geoms(m: mujoco.MjModel, which: str) -> list[int]:
    names = [m.geom(i).name for i in range(m.ngeom)]
    if which == "pad":
        return [i for i, n in enumerate(names) if "_pad_" in n or n == "object"]
    if which == "corner":
        return [i for i, n in enumerate(names) if n.startswith("object_corner")]
    return list(range(m.ngeom))


def _corner_radius_model(radius_m: float) -> mujoco.MjModel:
    """The shipped model with the cube's corner spheres of ``radius_m``, their centres at
    ``half - radius_m`` from the cube's centre on each axis (so they touch the faces' planes)."""
    spec = mujoco.MjSpec.from_file(str(E.arm_model_path()))
    half = float(spec.geom("object").size[0])
    for g in spec.geoms:
        if g.name.startswith("object_corner"):
            g.size[0] = radius_m
            g.pos = [np.sign(v) * (half - radius_m) for v in g.pos]
    return spec.compile()


def variant_model(name: str) -> mujoco.MjModel:
    """The shipped model with the changes ``name`` spells (see the module docstring)."""
    parts = name.split("+")
    radius = [p for p in parts if p.startswith("cr") and p[2:].isdigit()]
    m = _corner_radius_model(int(radius[0][2:]) / 1000) if radius else E.load_model()
    for part in parts:
        if part == "base" or part in radius:
            continue
        if part in ("euler", "implicit", "implicitfast"):
            m.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{part.upper()}")
        elif part == "ell":
            m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        elif part == "dt25":
            m.opt.timestep = 0.0025
        elif part.startswith("it") and part[2:].isdigit():
            m.opt.iterations = int(part[2:])
            m.opt.ls_iterations = max(8, int(part[2:]))
        elif part.startswith("pf") and part[2:].isdigit():
            m.geom_friction[_geoms(m, "pad"), 0] = int(part[2:]) / 10
        else:
            for prefix in ("sr", "pad", "corner"):
                if part.startswith(prefix) and part[len(prefix) :].isdigit():
                    m.geom_solref[_geoms(m, prefix), 0] = int(part[len(prefix) :]) / 1000
                    break
            else:
                raise SystemExit(f"unknown variant part {part!r} (see --help)")
    return m


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--params", default=str(ROOT / "experiments" / "results" / "mjx_arm" / "best.npy")
    )
    p.add_argument("--seeds", type=int, nargs="+", required=True, help="development seeds only")
    p.add_argument("--scenes", type=positive_int, default=200)
    p.add_argument("--variants", nargs="+", default=["base", "sr20", "pad20", "dt25"])
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)
    full = np.load(args.params)
    task = MjxArmTask.build("kinematic", scenes=1, base=full, grasp_holds=holds_design(full))
    policy = circuit_policy(task.controller, task.params_of(task.initial_vector()))
    command = "python benchmarks/arm_contact_stability.py " + " ".join(argv or sys.argv[1:])
    for seed in args.seeds:
        scenes = task.test_scenes(args.scenes, seed)
        for name in args.variants:
            m = variant_model(name)
            env = E.make_env(ranges=task.env.ranges, model=m)
            t0 = time.perf_counter()
            metrics, rec = run_episodes(env, policy, scenes, "mujoco", record=True, host_model=m)
            step = np.linalg.norm(np.diff(rec["obj"], axis=1), axis=-1).max(axis=1)
            row = {
                "benchmark": "arm_contact_stability",
                "variant": name,
                "params": str(args.params),
                "seed": seed,
                "split": "test",
                "scenes": args.scenes,
                "success_rate": float(np.mean(metrics["success"])),
                "blown_up": int(np.sum(step > JUMP_M)),
                "timestep_s": float(m.opt.timestep),
                "scene_constants": "mj_setConst after the scene scaling",
                "seconds": round(time.perf_counter() - t0, 1),
                "command": command,
                **run_record(),
            }
            print(append_record(args.out, row), flush=True)


if __name__ == "__main__":
    main()
