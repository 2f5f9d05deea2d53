"""Development-seed analysis of the avoidance episodes (``wormjax.tasks.rover.episodes.run_avoidance``)
whose closest approach to the obstacle is under 5 cm, that touch anything, or that never stop:
for each, whether the obstacle is taken away, how far ahead of the arc's start the rover was
flagged, the command active when the obstacle appears (where the environment placed it,
``EnvState.appear_tick``; ``avoidance_mode.txt`` was written when that was 150 ticks after the
first reversing tick from the flag on), the rear sonars when ``back_in`` starts, and the outcome. Trained vector (or
``--design``), MuJoCo's C engine, the test stream of development seeds (never reported as held
out). Usage:

    python experiments/results/rover_design/analysis/avoidance_mode.py --seeds 901 902 \\
        --out avoidance_mode.txt

Its output goes to ``--out`` (default avoidance_mode.txt beside it; printed as well).
"""

import argparse
from pathlib import Path

import jax
import numpy as np
from blocked_deep import dev_vectors

from wormjax.tasks.rover import controller as RC
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover import episodes as E
from wormjax.tasks.rover.street import TEST_RANGES, draw_scenes, scene_key
from wormjax.tasks.rover.task import RoverParkingTask

HERE = Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[901, 902])
    p.add_argument("--scenes", type=int, default=50)
    p.add_argument("--design", action="store_true")
    p.add_argument("--out", default=str(HERE / "avoidance_mode.txt"))
    args = p.parse_args(argv)
    task = RoverParkingTask.build(scenes=1)
    name, x = dev_vectors(task)["design" if args.design else "trained"]
    names = task.controller.structure.names
    cmd = [names.index(c) for c in RC.PRIMITIVES]
    X, Y = rv.obs_index("x_m"), rv.obs_index("y_m")
    found = rv.obs_index("spot_found")
    sonar = rv.obs_index("sonar_left_m"), rv.obs_index("sonar_right_m")
    lines = [f"# avoidance_mode.py {name}, {args.scenes} avoidance scenes a seed"]
    for seed in args.seeds:
        scenes = draw_scenes(scene_key(seed, "test"), args.scenes, TEST_RANGES, rv.CTRL_DT_S)
        half = (args.scenes + 1) // 2  # as run_avoidance: the first half's obstacle is removed
        lines.append(f"seed {seed}")
        for lo, hi, remove in ((0, half, E.AVOIDANCE_REMOVE_TICKS), (half, args.scenes, -1)):
            env = E._avoidance_env(TEST_RANGES, remove)
            part = jax.tree.map(lambda a, lo=lo, hi=hi: a[lo:hi], scenes)
            m, rec = E.run_episodes(
                env, task.policy(x), part, "mujoco", E.AVOIDANCE_EPISODE_TICKS, record=True
            )
            for i in range(hi - lo):
                close = m["min_obstacle_clearance_m"][i] < 0.05
                if not (close or m["contact"][i] or not m["stopped"][i]):
                    continue
                o, v = rec["obs"][i], rec["policy"][i]
                flag = int(np.argmax(o[:, found] > 0.5))
                # the tick the environment placed it (EnvState.appear_tick; -1: never)
                appear = int(rec["appear_tick"][i][-1])
                back_in = int(np.argmax(v[:, cmd[2]] > -40.0))
                ahead = float(RC.ahead_of_arc_start(o[flag, X], o[flag, Y]))
                lines.append(
                    f"  scene {lo + i:2d} (obstacle {'removed' if remove >= 0 else 'stays'}): "
                    f"flagged {ahead:+.3f} m ahead of the arc's start; at the obstacle's "
                    f"appearance {RC.PRIMITIVES[int(np.argmax(v[appear, cmd]))] if appear >= 0 else 'never'}; sonars "
                    f"{o[back_in, sonar[0]]:.2f} / {o[back_in, sonar[1]]:.2f} m as back_in "
                    f"starts; closest {m['min_obstacle_clearance_m'][i]:.3f} m, contact "
                    f"{bool(m['contact'][i])}, stopped {bool(m['stopped'][i])}, parked "
                    f"{bool(m['parked'][i])}"
                )
    text = "\n".join(lines)
    print(text)
    Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
