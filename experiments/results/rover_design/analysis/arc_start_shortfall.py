"""Development-seed analysis of where the arc starts (``wormjax.tasks.rover.controller``): for each
parking episode, how far the rover is ahead of the arc's start (``ARC_START_X_M`` +
``ARC_START_SLOPE`` y, target frame, odometry) when ``pull_up`` starts (the flag) and when
``arc_in`` starts, and for every scene that fails or touches a car, the final pose by odometry
beside the true error. Trained vector (or ``--design``), MuJoCo's C engine, the test stream of
development seeds (never reported as held out); ``--no-pull`` runs the controller with the forward
pull at rest (as ``pull_up_reverse.py --tol -1``). Usage:

    python experiments/results/rover_design/analysis/arc_start_shortfall.py --seed 901 \\
        --noise-std 0.02 --noise-draws 5 [--no-pull] [--design] --out arc_start_shortfall.txt

Its output goes to ``--out`` (default arc_start_shortfall.txt beside it; printed as well).
"""

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from blocked_deep import dev_vectors
from pull_up_reverse import PULL_AT_REST

from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import EPISODE_TICKS, run_episodes
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=901)
    p.add_argument("--scenes", type=int, default=200)
    p.add_argument("--noise-std", type=float, default=0.0)
    p.add_argument("--noise-draws", type=int, default=1)
    p.add_argument("--no-pull", action="store_true")
    p.add_argument("--design", action="store_true")
    p.add_argument("--out", default=str(HERE / "arc_start_shortfall.txt"))
    args = p.parse_args(argv)
    if args.no_pull:  # as pull_up_reverse.py --tol -1
        for name, value in PULL_AT_REST.items():
            setattr(RC, name, value)
    base = RoverParkingTask.build(scenes=1)
    task = dataclasses.replace(base, controller=RC.make_rover_controller())
    name, clean = dev_vectors(base)["design" if args.design else "trained"]
    cmd = [task.controller.structure.names.index(c) for c in RC.PRIMITIVES[:2]]
    X, Y, TH = rv.obs_index("x_m"), rv.obs_index("y_m"), rv.obs_index("theta_rad")
    rng = np.random.default_rng(0)  # the draws of benchmarks/rover_controller.py --noise-seed 0
    scenes = draw_scenes(scene_key(args.seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S)
    idx = np.arange(args.scenes)
    lines = [
        f"# arc_start_shortfall.py {name}, seed {args.seed}, noise {args.noise_std}, "
        f"forward pull {'off' if args.no_pull else 'on'}"
    ]
    for draw in range(args.noise_draws if args.noise_std else 1):
        x = clean + rng.normal(0.0, args.noise_std, clean.shape) if args.noise_std else clean
        m, rec = run_episodes(
            task.test_env, task.policy(x), scenes, "mujoco", EPISODE_TICKS, record=True
        )
        pol, obs = rec["policy"], rec["obs"]

        def ahead(t):
            return np.asarray(RC.ahead_of_arc_start(obs[idx, t, X], obs[idx, t, Y]))

        flag = ahead(np.argmax(pol[:, :, cmd[0]] > -45.0, axis=1))
        arc = ahead(np.argmax(pol[:, :, cmd[1]] > -45.0, axis=1))
        hit, ok = m["contact"].astype(bool), m["parked"].astype(bool)
        pct = (0, 5, 50, 95)
        lines.append(
            f"draw {draw}: parked {ok.mean():.3f}, collisions {hit.sum()}; ahead of the start at "
            f"the flag, percentiles {pct}: {np.percentile(flag, pct).round(3)} m, more than 2 cm "
            f"short in {(flag < -0.02).sum()}; at arc_in's start: {np.percentile(arc, pct).round(3)}"
        )
        for s in np.flatnonzero(hit | ~ok):
            lines.append(
                f"  scene {s:3d}: contact {bool(hit[s])}, ahead at the flag {flag[s]:+.3f} m, at "
                f"arc_in {arc[s]:+.3f} m; true error {m['position_error_m'][s]:.3f} m, by odometry "
                f"x {obs[s, -1, X]:+.3f} y {obs[s, -1, Y]:+.3f} m, heading "
                f"{np.rad2deg(obs[s, -1, TH]):+.1f} deg; odometry error "
                f"{m['odometry_error_m'][s]:.3f} m"
            )
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
