"""Stage (b) of the joint-space arm controller's training (wormjax.tasks.arm.stages), from the
design's default weights, on the kinematic surrogate on a CPU: the loss before and after, the grip
point's error to each phase's goal at the phase's end and the forced-command success on held-out
training-distribution scenes of another key. Saves the whole trained weight vector (every
trainable entry of the controller, ``ravel_trainable`` order) as ``--save`` and appends one JSON
line (with device, versions, seed) to ``--out``.

    python benchmarks/arm_stages.py --motor-steps 2000 --trigger-steps 300 --seed 0
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from records import append_record, positive_int

from wormjax.circuit.compiled import count_trainable, ravel_trainable
from wormjax.controllers.base import circuit_policy
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.controller import make_arm_controller
from wormjax.tasks.arm.kinematics import TIMELINE, grip_fk
from wormjax.tasks.arm.scenes import TRAIN_RANGES, draw_scenes, scene_key
from wormjax.tasks.arm.stages import (
    forced_controller,
    motor_loss,
    motor_mask,
    phase_goals,
    train_motor_stage,
    train_trigger_stage,
    trigger_loss,
    trigger_mask,
)
from wormjax.tasks.arm.surrogate import surrogate_episode, surrogate_metrics
from wormjax.tasks.arm.task import MjxArmTask, command_order_ok
from wormjax.tasks.evaluation import run_record

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "arm_joint"


def _figures(env, forced, params, scenes) -> dict:
    ends = [round(t / env.config.ctrl_dt_s) for _, t, _, _ in TIMELINE]

    def one(scene):
        record = lambda s, c, o, a: s.grip  # noqa: E731
        out = surrogate_episode(env, circuit_policy(forced, params), scene, record=record)
        goals = jax.vmap(lambda g: grip_fk(g[:7]))(phase_goals(env, scene))
        loss = motor_loss(forced, env, params, scene)
        return surrogate_metrics(env, out.state), out.record, goals, loss

    m, grip, goals, loss = jax.jit(jax.vmap(one))(scenes)
    grip, goals = np.asarray(grip), np.asarray(goals)
    err = np.stack(
        [np.linalg.norm(grip[:, e - 1] - goals[:, k], axis=1) for k, e in enumerate(ends)], 1
    )
    return {
        "loss": float(np.mean(np.asarray(loss))),
        "grip_error_at_phase_end_m": dict(
            zip([p[0] for p in TIMELINE], np.round(err.mean(0), 4).tolist())
        ),
        "forced_success_rate": float(np.mean(np.asarray(m["success"]))),
        "mean_place_error_m": float(np.mean(np.asarray(m["place_error_m"]))),
    }


def _stacked(ctl, params, scenes, simulator: str) -> dict:
    """The whole network, nothing forced, on the surrogate or a simulator
    (:meth:`~wormjax.tasks.arm.task.MjxArmTask.episodes`)."""
    task = MjxArmTask.build(
        "kinematic", scenes=1, base=np.asarray(ravel_trainable(params, ctl.mask))
    )
    m, rec = task.episodes(task.initial_vector(), scenes, simulator, record=True)
    order = np.array([command_order_ok(task.controller, v) for v in rec["v_mv"]])
    return {
        "simulator": simulator,
        "scenes": int(order.shape[0]),
        "success_rate": float(np.mean(m["success"])),
        "command_order_ok_rate": float(np.mean(order)),
        "mean_place_error_m": float(np.mean(m["place_error_m"])),
    }


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--motor-steps", type=positive_int, default=1500)
    p.add_argument("--trigger-steps", type=positive_int, default=300)
    p.add_argument("--trigger-lr", type=float, default=0.05)
    p.add_argument("--c-scenes", type=positive_int, default=32)
    p.add_argument("--batch", type=positive_int, default=8)
    p.add_argument("--lr", type=float, default=0.03)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-scenes", type=positive_int, default=32)
    p.add_argument("--save", default=str(OUT / "stages.npy"))
    p.add_argument("--out", default=str(OUT / "results.jsonl"))
    args = p.parse_args(argv)
    env = E.make_env(ranges=TRAIN_RANGES)
    ctl = make_arm_controller()
    forced = forced_controller(ctl, env.config)
    held_out = draw_scenes(scene_key(args.seed + 1000, "train"), args.eval_scenes, TRAIN_RANGES)
    before = _figures(env, forced, ctl.params, held_out)
    print("untrained", before, flush=True)
    t0 = time.perf_counter()

    def progress(stage, steps):
        def show(i, value):
            if i % 100 == 0 or i == steps - 1:
                print(
                    f"{stage} step {i}: loss {value:.4f} ({time.perf_counter() - t0:.0f} s)",
                    flush=True,
                )

        return show

    draw = lambda k, n: draw_scenes(k, n, TRAIN_RANGES)  # noqa: E731
    params, _ = train_motor_stage(
        ctl, env, draw, steps=args.motor_steps, batch=args.batch, lr=args.lr, seed=args.seed,
        progress=progress("motor", args.motor_steps),
    )  # fmt: skip
    motor_s = time.perf_counter() - t0
    after = _figures(env, forced, params, held_out)
    print("motor stage", after, flush=True)
    trig = jax.jit(lambda p: jnp.mean(jax.vmap(lambda s: trigger_loss(ctl, env, p, s))(held_out)))
    trigger_before = float(trig(params))
    params, _ = train_trigger_stage(
        ctl, env, draw, params=params, steps=args.trigger_steps, batch=args.batch,
        lr=args.trigger_lr, seed=args.seed + 1, progress=progress("trigger", args.trigger_steps),
    )  # fmt: skip
    train_s = time.perf_counter() - t0
    trigger_after = float(trig(params))
    print(f"trigger stage: loss {trigger_before:.4f} -> {trigger_after:.4f}", flush=True)
    dev_c = draw_scenes(scene_key(args.seed + 2000, "train"), args.c_scenes, TRAIN_RANGES)
    stacked = {
        "untrained_surrogate": _stacked(ctl, ctl.params, held_out, "surrogate"),
        "surrogate": _stacked(ctl, params, held_out, "surrogate"),
        "mujoco": _stacked(ctl, params, dev_c, "mujoco"),
    }
    print("stacked", stacked, flush=True)
    Path(args.save).parent.mkdir(parents=True, exist_ok=True)
    np.save(args.save, np.asarray(ravel_trainable(params, ctl.mask)))
    record = {
        "benchmark": "arm_stages",
        "motor_steps": args.motor_steps,
        "trigger_steps": args.trigger_steps,
        "trigger_lr": args.trigger_lr,
        "batch": args.batch,
        "lr": args.lr,
        "seed": args.seed,
        "eval_scenes": args.eval_scenes,
        "eval_key": f"scene_key({args.seed + 1000}, 'train')",
        "motor_trainable": int(count_trainable(motor_mask(ctl))),
        "trigger_trainable": int(count_trainable(trigger_mask(ctl))),
        "motor_s": round(motor_s, 1),
        "train_s": round(train_s, 1),
        "untrained": before,
        "motor_stage": after,
        "trigger_loss": {"before": trigger_before, "after": trigger_after},
        "stacked": stacked,
        "c_engine_scenes_key": f"scene_key({args.seed + 2000}, 'train')",
        "saved": str(args.save),
        "command": "python benchmarks/arm_stages.py " + " ".join(argv or sys.argv[1:]),
        **run_record(),
    }
    print(append_record(args.out, record))
    return record


if __name__ == "__main__":
    main()
