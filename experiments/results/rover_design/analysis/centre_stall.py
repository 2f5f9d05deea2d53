"""Development record of where ``centre`` ends (``wormjax.tasks.rover.controller.CENTRED_RAD``):
for the shipped trained vector and the design's weights, the share of parkings in which ``stop``
comes (its command neuron above -40 mV), the parked share, and the rovers' final estimated
heading and position where it never comes; ``--centred-rad`` sets the heading tolerance (0.03:
the scripted ``aligned_rad``, as until 2026-12-18). MuJoCo's C engine, 200 parking scenes of the
test stream of development seeds (never reported as held out). Usage:

    python experiments/results/rover_design/analysis/centre_stall.py --seeds 901 \\
        --centred-rad 0.03 0.06 --out centre_stall.txt
"""

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from blocked_deep import dev_vectors

from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.episodes import run_episodes
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[901])
    p.add_argument("--scenes", type=int, default=200)
    p.add_argument("--centred-rad", type=float, nargs="+", default=[RC.CENTRED_RAD])
    p.add_argument("--out", default=str(HERE / "centre_stall.txt"))
    args = p.parse_args(argv)
    base = RoverParkingTask.build(scenes=1)
    x_idx, th_idx = rv.obs_index("x_m"), rv.obs_index("theta_rad")
    lines = [f"# centre_stall.py, {args.scenes} parking scenes a seed, C engine"]
    default = RC.CENTRED_RAD
    try:
        for tol in args.centred_rad:
            RC.CENTRED_RAD = tol  # read when the sensors are traced
            task = dataclasses.replace(base, controller=RC.make_rover_controller())
            stop = task.controller.structure.names.index("stop")
            for seed in args.seeds:
                scenes = draw_scenes(
                    scene_key(seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S
                )
                for which in ("trained", "design"):
                    name, x = dev_vectors(base)[which]
                    m, rec = run_episodes(
                        rv.make_env(TEST_RANGES), task.policy(x), scenes, "mujoco", record=True
                    )
                    fired = rec["policy"][:, :, stop].max(1) > -40.0
                    th = np.abs(rec["obs"][:, -1, th_idx])[~fired]
                    xx = np.abs(rec["obs"][:, -1, x_idx])[~fired]
                    line = (
                        f"CENTRED_RAD {tol}, seed {seed}, {name}: parked {m['parked'].mean():.3f}, "
                        f"stop comes in {fired.mean():.3f}"
                    )
                    if th.size:
                        line += (
                            f"; where it does not, final estimate |theta| {th.min():.4f}-"
                            f"{th.max():.4f} rad, |x| {xx.min():.4f}-{xx.max():.4f} m"
                        )
                    print(line, flush=True)
                    lines.append(line)
    finally:
        RC.CENTRED_RAD = default
    Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
