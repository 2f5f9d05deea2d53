"""Development-seed analysis of the parking collisions of the trained vector: in each collided
scene, the first tick of contact, what was touched (the car behind the spot, the car ahead of
it, the curb), by which footprint corner, in which primitive, and the scene's draw (lateral gap,
spot length, start heading, latency) beside the median of the scenes that did not collide.
C engine, test stream of development seeds (never reported as held out). Usage:

    python experiments/results/rover_design/analysis/collision_mode.py --seeds 904 905 --scenes 200
    python experiments/results/rover_design/analysis/collision_mode.py --seeds 901 --noise-std 0.02 \
        --noise-draws 5 --out collision_mode_noise.txt

Its output goes to ``--out`` (default collision_mode.txt beside it; printed as well);
collision_mode_before.txt is the same analysis at commit 12a6382, before ``pull_up`` reversed.
"""

import argparse
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import EPISODE_TICKS, run_episodes
from wormjax.tasks.rover.geometry import corners, separation
from wormjax.tasks.rover.street import (
    ROBOT_HALF_WIDTH_M,
    ROBOT_LENGTH_M,
    TEST_RANGES,
    draw_scenes,
    footprint,
    obstacles,
    scene_key,
)
from wormjax.tasks.rover.task import RoverParkingTask

ROOT = Path(__file__).resolve().parents[4]
BOXES = ("car before last", "car behind spot", "car ahead of spot", "car after next", "curb")
CORNERS = ("front-left", "front-right", "rear-right", "rear-left")


def _touch(pose, scene):
    """(box index, corner index, separation) of the nearest box at ``pose``: the corner is the
    footprint corner deepest along the separating axis (nearest to the box's centre)."""
    box = footprint(pose)
    obs = obstacles(scene)
    seps = jax.vmap(lambda b: separation(box, b))(obs)
    i = jnp.argmin(seps)
    cs = corners(box)
    d = jnp.linalg.norm(cs - obs[i, :2], axis=1)
    return i, jnp.argmin(d), seps[i]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[904, 905])
    p.add_argument("--scenes", type=int, default=200)
    p.add_argument("--noise-std", type=float, default=0.0, help="Gaussian noise on every weight")
    p.add_argument("--noise-draws", type=int, default=1)
    p.add_argument("--out", default=str(Path(__file__).with_suffix(".txt")))
    args = p.parse_args(argv)
    task = RoverParkingTask.build(scenes=1)
    trained = np.load(ROOT / "experiments/results/mjx_parking/best.npy")
    names = task.controller.structure.names
    cmd = [names.index(n) for n in RC.PRIMITIVES]
    lines = []
    rng = np.random.default_rng(0)  # the draws of benchmarks/rover_controller.py --noise-seed 0
    draws = args.noise_draws if args.noise_std else 1
    runs = [
        (
            seed,
            d,
            trained + rng.normal(0.0, args.noise_std, trained.shape) if args.noise_std else trained,
        )
        for seed in args.seeds
        for d in range(draws)
    ]
    for seed, draw, x in runs:
        if args.noise_std:
            lines.append(f"noise {args.noise_std} on every weight, draw {draw}")
        scenes = draw_scenes(scene_key(seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S)
        m, rec = run_episodes(
            task.test_env, task.policy(x), scenes, "mujoco", EPISODE_TICKS, record=True
        )
        hit = np.flatnonzero(m["contact"])
        lines.append(
            f"seed {seed}: parked {m['parked'].mean():.3f}, collisions {hit.size} of {args.scenes}"
        )
        lat = np.asarray(scenes.start[:, 1]) - ROBOT_HALF_WIDTH_M
        spot = np.asarray(scenes.spot[:, 1] - scenes.spot[:, 0]) / ROBOT_LENGTH_M
        head = np.rad2deg(np.asarray(scenes.start[:, 2]))
        lag = np.asarray(scenes.latency_ticks) * rv.CTRL_DT_S
        ok = ~m["contact"]
        lines.append(
            f"  no-collision median: lateral gap {np.median(lat[ok]):.2f} m, spot "
            f"{np.median(spot[ok]):.2f} L, heading {np.median(head[ok]):+.1f} deg, latency "
            f"{np.median(lag[ok]):.2f} s"
        )
        for s in hit:
            scene = jax.tree.map(lambda a: a[s], scenes)
            poses = rec["pose"][s]
            sep = np.asarray(
                jax.vmap(lambda q: _touch(q, scene)[2])(jnp.asarray(poses, jnp.float32))
            )
            t = int(np.argmax(sep <= 0.0))
            box, corner, _ = _touch(jnp.asarray(poses[t], jnp.float32), scene)
            v = rec["policy"][s, t]
            active = RC.PRIMITIVES[int(np.argmax(v[cmd]))]
            # the pose where the spot was flagged: the first tick pull_up leads
            flag = int(np.argmax(rec["policy"][s, :, cmd[0]] > -45.0))
            gap_at_flag = poses[flag, 1] - ROBOT_HALF_WIDTH_M
            ahead = poses[flag, 0] - float(scene.spot[1])
            lines.append(
                f"  scene {s:3d}: tick {t:4d} {active:8s} {BOXES[int(box)]:17s} "
                f"{CORNERS[int(corner)]:11s} lateral gap {lat[s]:.2f} m (at flag {gap_at_flag:.2f},"
                f" centre {ahead:+.2f} m past the spot), spot {spot[s]:.2f} L, heading "
                f"{head[s]:+.1f} deg, latency {lag[s]:.2f} s, parked-pose error "
                f"{m['position_error_m'][s]:.3f} m"
            )
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
