"""Development record of where the avoidance obstacle appears (``wormjax.tasks.rover.env``) and
what the rear sonars see of it, one variant a call (``--out``). Rules (``--rule``):
``first-reverse``, exactly ``AVOIDANCE_APPEAR_TICKS`` after the first reversing tick, however
the rover moves and wherever the box falls (until 2026-12-18); ``code``, the environment's rule
(from then on, the first tick the rover backs up fast and straight, ``BACKING_MPS`` and
``STRAIGHT_RADPS``, with the box ``OBSTACLE_FREE_M`` clear of the cars and the curb, ``--free-m``).
Sonars (``--sonars``): ``ring``, the P3-AT's rear transducers where ARIA's ``p3at.p`` has them (the
code's), or ``corner``, both pairs at the rear corners' 0.2 m from the centre line (until
2026-12-18). ``--block-mv`` sets the controller's ``ARC_IN_BLOCK_MV``; ``--no-zupt`` integrates the gyro while the rover stands (as
until 2026-12-18). For each seed: the avoidance summary with the share of scenes whose obstacle
appeared at all, then every scene whose closest approach to the obstacle is under 6 cm, with the
command active when it appeared, the true yaw rate then, and the nearer rear sonar when the
approach first came within 8 cm (a rover whose sonars read far there passed the obstacle beside
its path), and every scene that collided or did not park after the obstacle went. Trained vector
(or ``--design``), MuJoCo's C engine, the test stream of development seeds (never reported as held
out). Usage:

    python experiments/results/rover_design/analysis/avoidance_path.py --seeds 901 902 \
        --sonars corner --rule first-reverse --no-zupt \
        --out avoidance_path_before.txt
"""

import argparse
import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from blocked_deep import dev_vectors

from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover import episodes as E
from wormjax.tasks.rover import sensors
from wormjax.tasks.rover.geometry import separation
from wormjax.tasks.rover.street import (
    ROBOT_HALF_LENGTH_M,
    TEST_RANGES,
    draw_scenes,
    footprint,
    scene_key,
)
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent
RULES = {
    "first-reverse": {"STRAIGHT_RADPS": np.inf, "BACKING_MPS": -np.inf, "OBSTACLE_FREE_M": -np.inf},
    "code": {n: getattr(rv, n) for n in ("STRAIGHT_RADPS", "BACKING_MPS", "OBSTACLE_FREE_M")},
}
"""Each rule's environment constants: ``first-reverse`` places the obstacle exactly
``AVOIDANCE_APPEAR_TICKS`` after the first reversing tick, however the rover moves and wherever
the box falls (until 2026-12-18); ``code`` is the environment's rule."""
CORNER_SONARS = tuple(
    sensors.Beam(
        (-ROBOT_HALF_LENGTH_M, side * 0.2), np.pi - side * np.deg2rad(a), sensors.SONAR_MAX_M
    )
    for side in (1.0, -1.0)
    for a in (10.0, 30.0)
)
"""The rear sonars as they were until 2026-12-18."""


def _scene_lines(m, rec, lo, remove, cmd):
    """The close approaches of one half of a seed's avoidance scenes."""
    sonar = rv.obs_index(("sonar_left_m", "sonar_right_m"))
    out = []
    for i in np.flatnonzero(m["min_obstacle_clearance_m"] < 0.06):
        pose, o, v = rec["pose"][i], rec["obs"][i], rec["policy"][i]
        th = np.unwrap(pose[:, 2])
        appear = int(rec["appear_tick"][i][-1])
        box = jnp.asarray(rec["obstacle"][i][appear])  # the box the environment placed
        seps = np.array(jax.vmap(lambda p, b=box: separation(footprint(p), b))(jnp.asarray(pose)))
        seps[:appear] = np.inf
        if remove >= 0:
            seps[appear + remove :] = np.inf
        t8 = int(np.argmax(seps < 0.08))
        yaw = (th[appear] - th[appear - 2]) / (2 * rv.CTRL_DT_S)
        out.append(
            f"  scene {lo + i:2d} (obstacle {'removed' if remove >= 0 else 'stays'}): appeared at "
            f"tick {appear} in {RC.PRIMITIVES[int(np.argmax(v[appear, cmd]))]}, yaw rate "
            f"{yaw:+.2f} rad/s; nearer rear sonar {o[t8, sonar].min():.2f} m when first within "
            f"8 cm; closest {m['min_obstacle_clearance_m'][i]:.3f} m, contact "
            f"{bool(m['contact'][i])}, stopped {bool(m['stopped'][i])}, parked "
            f"{bool(m['parked'][i])}"
        )
    failed = m["contact"] | (~m["parked"] if remove >= 0 else False)
    for i in np.flatnonzero(failed & (m["min_obstacle_clearance_m"] >= 0.06)):
        v, appear = rec["policy"][i], int(rec["appear_tick"][i][-1])
        when = RC.PRIMITIVES[int(np.argmax(v[appear, cmd]))] if appear >= 0 else "never"
        out.append(
            f"  scene {lo + i:2d} (obstacle {'removed' if remove >= 0 else 'stays'}): appeared in "
            f"{when}; contact {bool(m['contact'][i])}, parked {bool(m['parked'][i])}, position "
            f"error {m['position_error_m'][i]:.3f} m, heading error "
            f"{m['heading_error_deg'][i]:.1f} deg, odometry error {m['odometry_error_m'][i]:.3f} m"
        )
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[901, 902])
    p.add_argument("--scenes", type=int, default=50)
    p.add_argument("--rule", nargs="+", choices=sorted(RULES), default=["code"])
    p.add_argument("--sonars", choices=("ring", "corner"), default="ring")
    p.add_argument("--block-mv", type=float, default=RC.ARC_IN_BLOCK_MV)
    p.add_argument("--free-m", type=float, default=rv.OBSTACLE_FREE_M, help="the code rule's")
    p.add_argument("--no-zupt", action="store_true", help="integrate the gyro while standing too")
    p.add_argument("--design", action="store_true")
    p.add_argument("--out", default=str(HERE / "avoidance_path.txt"))
    args = p.parse_args(argv)
    base = RoverParkingTask.build(scenes=1)
    name, x = dev_vectors(base)["design" if args.design else "trained"]
    # module constants are read when the circuit is built and when the step is traced
    RC.ARC_IN_BLOCK_MV = args.block_mv
    if args.sonars == "corner":
        sensors.SONARS = CORNER_SONARS
    if args.no_zupt:
        sensors.STANDING_M_PER_S = -1.0
    task = dataclasses.replace(base, controller=RC.make_rover_controller())
    names = task.controller.structure.names
    cmd = [names.index(c) for c in RC.PRIMITIVES]
    lines = [
        f"# avoidance_path.py {name}, {args.scenes} avoidance scenes a seed, C engine; sonars "
        f"{args.sonars}, ARC_IN_BLOCK_MV {args.block_mv}, "
        f"the code rule's OBSTACLE_FREE_M {args.free_m}, zero-velocity update {not args.no_zupt}"
    ]
    for rule in args.rule:
        for n, v in RULES[rule].items():
            setattr(rv, n, v)
        if rule == "code":
            rv.OBSTACLE_FREE_M = args.free_m
        E._avoidance_env.cache_clear()
        E._host_simulator.cache_clear()
        for seed in args.seeds:
            scenes = draw_scenes(scene_key(seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S)
            half = (args.scenes + 1) // 2  # as run_avoidance: the first half's obstacle goes
            close, parts = [], []
            for lo, hi, remove in ((0, half, E.AVOIDANCE_REMOVE_TICKS), (half, args.scenes, -1)):
                env = E._avoidance_env(TEST_RANGES, remove)
                part = jax.tree.map(lambda a, lo=lo, hi=hi: a[lo:hi], scenes)
                m, rec = E.run_episodes(
                    env, task.policy(x), part, "mujoco", E.AVOIDANCE_EPISODE_TICKS, record=True
                )
                m["removed"] = np.full(hi - lo, remove >= 0)
                m["appeared"] = rec["appear_tick"][:, -1] >= 0
                tick = np.maximum(rec["appear_tick"][:, -1], 0)
                on = np.argmax(rec["policy"][np.arange(hi - lo), tick][:, cmd], -1)
                m["appeared_in"] = np.where(m["appeared"], on, -1)
                parts.append(m)
                close += _scene_lines(m, rec, lo, remove, cmd)
            merged = {k: np.concatenate([q[k] for q in parts]) for k in parts[0]}
            s = E.avoidance_summary(merged, TEST_RANGES)
            keep = (
                "collision_rate",
                "min_clearance_m",
                "min_obstacle_clearance_m",
                "stopped_rate",
                "parked_after_removal_rate",
            )
            head = {k: round(float(s[k]), 4) for k in keep}
            where = [RC.PRIMITIVES[k] if k >= 0 else "never" for k in merged["appeared_in"]]
            head |= {"appeared_rate": float(merged["appeared"].mean())}
            head = json.dumps(
                head | {"appeared_in": {w: where.count(w) for w in sorted(set(where))}}
            )
            lines.append(f"rule {rule}, seed {seed}: {head}")
            lines += close
            print("\n".join(lines[-1 - len(close) :]), flush=True)
    Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
