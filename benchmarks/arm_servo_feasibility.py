"""Feasibility of issue 19's motor stage: can a layer of LTC servo neurons, built with the design
operators at their default weights, learn the arm's inverse kinematics over a square of targets by
gradient training (optax Adam, BPTT) on a joint-space kinematic surrogate?

Five joints (shoulder roll, shoulder pitch, elbow, wrist pitch, wrist roll); the targets are grip
points 8 cm above the cube (hover) in the A square (side ``--side``), the cube's yaw over +-45 deg;
the desired joint angles come from the offline closed-form IK (``grip_ik``; wrist roll = shoulder
roll - yaw). Network: 8 sensory neurons (target x, y, yaw, the 5 joint angles), per joint a pair of
servo interneurons (an excitatory and an inhibitory synapse from each target sensor; the joint's own
angle inhibits the + and excites the - neuron) and a pair of motor neurons (joint velocity, +-1.5
rad/s); every synapse's w and mu trainable, w kept >= 0. Surrogate: each joint integrates its
command (perfect position tracking), 3 s from the rest pose. Loss: mean squared joint error over
the last second, 32 random targets a step. Reported: the final |q - q*| on 64 held-out targets of
another key, untrained and trained. Appends one JSON line to
experiments/results/arm_servo/results.jsonl.

    python benchmarks/arm_servo_feasibility.py --lr 0.03 --steps 1500
"""

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax

from wormjax.circuit.circuit import Circuit, Role
from wormjax.circuit.compiled import ravel_trainable, unravel_trainable
from wormjax.controllers.base import build_controller, controller_init, controller_step
from wormjax.design import excitation, inhibition
from wormjax.tasks.arm.kinematics import grip_ik
from wormjax.tasks.evaluation import run_record

J = (0, 1, 3, 5, 6)  # roll, shoulder pitch, elbow, wrist pitch, wrist roll
JN = ("roll", "sp", "el", "wp", "wr")
RANGES = {"tx": (0.15, 0.40), "ty": (-0.3, 0.3), "yaw": (-0.8, 0.8)}
QR = {
    "roll": (-1.5, 1.5),
    "sp": (-0.5, 1.5),
    "el": (0.0, 2.2),
    "wp": (-0.5, 2.0),
    "wr": (-2.0, 2.0),
}
c = Circuit(name="servo")
sens = ["tx", "ty", "yaw"] + [f"q_{n}" for n in JN]
for s in sens:
    c = c.add_neuron(s, Role.SENSORY)
for n in JN:
    for sg in "+-":
        c = c.add_neuron(f"s_{n}{sg}", Role.INTER)
for n in JN:
    for sg in "+-":
        c = c.add_neuron(f"m_{n}{sg}", Role.MOTOR)
tr = frozenset({"w", "mu"})


def syn(c, f, a, b, w=1.0):
    c = f(c, a, b, w)
    return c.with_synapses(
        dataclasses.replace(s, trainable=tr)
        if (c.neurons[s.pre].name, c.neurons[s.post].name) == (a, b)
        else s
        for s in c.synapses
    )


for n in JN:
    ins = ["tx", "ty"] + (["yaw"] if n == "wr" else [])
    for sg in "+-":
        for i in ins:
            c = syn(c, excitation, i, f"s_{n}{sg}")
            c = syn(c, inhibition, i, f"s_{n}{sg}")
    c = syn(c, inhibition, f"q_{n}", f"s_{n}+")
    c = syn(c, excitation, f"q_{n}", f"s_{n}-")
    for sg in "+-":
        c = syn(c, excitation, f"s_{n}{sg}", f"m_{n}{sg}")
enc = {}
for i, s in enumerate(sens):
    lo, hi = RANGES[s] if s in RANGES else QR[s[2:]]
    enc[s] = (i, 50.0 / (hi - lo), -70.0 - 50.0 * lo / (hi - lo), np.inf)
motors = {}
for k, n in enumerate(JN):
    motors[f"m_{n}+"] = (k, 1.0, -70.0, -20.0, 1.5)
    motors[f"m_{n}-"] = (k, -1.0, -70.0, -20.0, 1.5)
ctl = build_controller(c, enc, motors, len(JN), dt_s=0.01)
mask = ctl.mask
p0 = ctl.params
x0 = ravel_trainable(p0, mask)
print("trainable", x0.shape, "neurons", c.n_neurons, "synapses", len(c.synapses))
q_home = grip_ik(jnp.array([0.2, 0.0, 0.2]))[jnp.array(J)]


def target_q(p, yaw):
    q = grip_ik(p)
    return q[jnp.array(J)].at[4].set(q[0] - yaw)


TICKS = 300


def episode(x, p, yaw):
    params = unravel_trainable(x, p0, mask)
    params = dataclasses.replace(params, w=jnp.maximum(params.w, 0.0))  # conductances >= 0
    qs = target_q(p, yaw)

    def tick(carry, _):
        v, q = carry
        obs = jnp.concatenate([p[:2], yaw[None], q])
        v, act = controller_step(ctl, params, v, obs)
        q = q + 0.01 * jnp.clip(act, -1.5, 1.5)
        return (v, q), q

    (_, q), traj = jax.lax.scan(tick, (controller_init(ctl, params), q_home), None, TICKS)
    return traj, qs


def loss(x, ps, yaws):
    traj, qs = jax.vmap(episode, (None, 0, 0))(x, ps, yaws)
    return jnp.mean((traj[:, -100:] - qs[:, None]) ** 2)


def draw(key, n, side=0.10):
    k1, k2 = jax.random.split(key)
    xy = jax.random.uniform(k1, (n, 2), minval=-side / 2, maxval=side / 2) + jnp.array([0.26, 0.13])
    p = jnp.concatenate([xy, jnp.full((n, 1), 0.095)], 1)
    return p, jax.random.uniform(k2, (n,), minval=-0.78, maxval=0.78)


ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--lr", type=float, default=0.03)
ap.add_argument("--steps", type=int, default=1500)
ap.add_argument("--side", type=float, default=0.10)
ap.add_argument("--seed", type=int, default=0)
args = ap.parse_args()
N = args.steps
opt = optax.adam(optax.cosine_decay_schedule(args.lr, N))


@jax.jit
def update(x, s, key):
    ps, yaws = draw(key, 32, args.side)
    value, g = jax.value_and_grad(loss)(x, ps, yaws)
    u, s = opt.update(g, s, x)
    x = optax.apply_updates(x, u)
    return x, s, value


test_p, test_y = draw(jax.random.key(999), 64, args.side)
ev = jax.jit(lambda x: jax.vmap(episode, (None, 0, 0))(x, test_p, test_y))


def report(x, tag):
    traj, qs = ev(x)
    err = np.abs(np.asarray(traj[:, -1] - qs))
    print(
        tag,
        "final |q-q*| rad mean per joint",
        np.round(err.mean(0), 3),
        "max",
        np.round(err.max(0), 3),
        flush=True,
    )
    return {
        "mean_abs_error_rad": dict(zip(JN, np.round(err.mean(0), 4).tolist())),
        "max_abs_error_rad": dict(zip(JN, np.round(err.max(0), 4).tolist())),
    }


before = report(x0, "untrained")
x, s = x0, opt.init(x0)
key = jax.random.key(args.seed)
t0 = time.time()
for it in range(N):
    key, k = jax.random.split(key)
    x, s, value = update(x, s, k)
    if it % 200 == 0:
        print(it, float(value), f"{time.time() - t0:.0f}s", flush=True)
after = report(x, "trained")
rec = {
    "benchmark": "arm_servo_feasibility",
    "side_m": args.side,
    "lr": args.lr,
    "steps": N,
    "seed": args.seed,
    "trainable": int(x0.shape[0]),
    "train_s": round(time.time() - t0, 1),
    "untrained": before,
    "trained": after,
    "command": "python benchmarks/arm_servo_feasibility.py " + " ".join(sys.argv[1:]),
    **run_record(),
}
out = (
    Path(__file__).resolve().parents[1] / "experiments" / "results" / "arm_servo" / "results.jsonl"
)
out.parent.mkdir(parents=True, exist_ok=True)
with out.open("a") as f:
    f.write(json.dumps(rec) + "\n")
print(json.dumps(rec))
