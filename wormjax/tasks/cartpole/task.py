"""The cart-pole task: the controller's synaptic weights as one vector, and its costs and figures.

Every particle is scored on the same ``scenes`` training start states (start angles stratified
over +-``start_angle_rad`` and drawn once from the experiment's seed, so a particle's cost is a
deterministic function of its vector). The cost of one episode of ``ticks`` ticks is the mean over
its ticks of :func:`tick_cost`: 1 for each tick after a failure, else ``penalty_weight`` times the
squared angle and position as fractions of their failure limits. A failure therefore always costs
more than any balanced tick, and among balancing controllers the one that keeps the pole upright
and the cart near the centre (far from the success thresholds) wins.

:func:`closed_loop` is the one rollout (:func:`wormjax.rollout.rollout`) the training, the
evaluation and the figures use. Held-out evaluation (:meth:`CartpoleTask.evaluate`): ``scenes``
start states drawn i.i.d. from ``seed``, :data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS` ticks,
success = never failed.
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit
from wormjax.circuit.compiled import (
    CircuitParams,
    count_trainable,
    params_to_circuit,
    ravel_trainable,
    unravel_trainable,
)
from wormjax.controllers.base import CircuitController, circuit_policy
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.base import EvalOptions, WholeVector, finite_cost
from wormjax.tasks.cartpole import env as cp
from wormjax.tasks.cartpole.controller import make_controller

__all__ = [
    "CAUGHT_TICKS",
    "training_angles",
    "tick_cost",
    "simulator",
    "closed_loop",
    "wilson_interval",
    "run_record",
    "CartpoleTask",
]


CAUGHT_TICKS = 200
"""Ticks (2 s) after which :meth:`CartpoleTask.evaluate` reports the largest |angle| again: how
close to the limit a caught pole still swings."""


def training_angles(scenes: int, seed: int, start_angle_rad: float) -> jax.Array:
    """Training start angles, shape (scenes,), rad: mirrored pairs (+a, -a), so that neither side is
    favoured; the first pair is the hardest start, +-``start_angle_rad`` itself, the others' sizes
    one uniform draw (from ``seed``) in each of the equal bins of (0, start_angle_rad) (stratified).
    An odd ``scenes`` drops the last negative one."""
    pairs = (scenes + 1) // 2
    u = jax.random.uniform(jax.random.key(seed), (pairs - 1,), jnp.float32)
    sizes = (jnp.arange(pairs - 1, dtype=jnp.float32) + u) / max(pairs - 1, 1)
    sizes = jnp.concatenate([jnp.ones((1,), jnp.float32), sizes]) * start_angle_rad
    return jnp.stack([sizes, -sizes], axis=1).reshape(-1)[:scenes]


def tick_cost(state: cp.EnvState, penalty_weight: float) -> jax.Array:
    """The cost of one tick (module docstring): 1 if failed, else ``penalty_weight`` * ((angle /
    ANGLE_LIMIT_RAD)^2 + (x / X_LIMIT_M)^2)."""
    angle = state.obs[cp.obs_index("angle_rad")] / cp.ANGLE_LIMIT_RAD
    x = state.obs[cp.obs_index("x_m")] / cp.X_LIMIT_M
    return jnp.where(state.failed, 1.0, penalty_weight * (angle**2 + x**2))


def simulator(env: cp.CartpoleEnv) -> Simulator:
    """The MJX cart-pole as a :class:`~wormjax.rollout.Simulator`."""
    return Simulator(
        functools.partial(cp.reset, env),
        functools.partial(cp.step, env),
        metrics=cp.episode_metrics,
    )


def _record_tick(s: cp.EnvState, v, obs, action) -> dict[str, jax.Array]:
    return {"obs": s.obs, "action": action, "v_mv": v, "failed": s.failed}


def closed_loop(
    env: cp.CartpoleEnv,
    controller: CircuitController,
    params: CircuitParams,
    state: cp.EnvState,
    ticks: int,
    penalty_weight: float = 0.0,
    record: bool = False,
):
    """Run the controller on the cart-pole for ``ticks`` ticks (:func:`wormjax.rollout.rollout`).

    Returns:
        A :class:`~wormjax.rollout.Rollout`: the final state, the final potentials (mV), the
        summed :func:`tick_cost` with ``penalty_weight``, and with ``record`` a dict of per-tick
        arrays: ``obs`` (ticks, 4), ``action`` (ticks, 1) N, ``v_mv`` (ticks, neurons),
        ``failed`` (ticks,).
    """
    return rollout(
        simulator(env),
        circuit_policy(controller, params),
        state,
        ticks,
        score=lambda s, t: tick_cost(s, penalty_weight),
        record=_record_tick if record else None,
    )


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % for the default ``z``)."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def run_record() -> dict[str, Any]:
    """Where a figure was computed: the device (``jax.devices()[0]``) and package versions."""
    versions = {}
    for name in ("wormjax", "jax", "jaxlib", "mujoco", "mujoco-mjx"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    device = jax.devices()[0]
    return {
        "device": str(device),
        "device_kind": getattr(device, "device_kind", ""),
        "cpu_count": os.cpu_count(),
        "versions": versions,
    }


@dataclass(frozen=True, eq=False)
class CartpoleTask(WholeVector):
    """The cart-pole controller's trainable weights as one vector, and costs of it.

    Attributes:
        controller: The compiled controller (:func:`~wormjax.tasks.cartpole.controller.make_controller`).
        env: The MJX cart-pole.
        ticks: Ticks of a training episode.
        start_angles: The training start angles, shape (scenes,), rad.
        penalty_weight: Weight of the angle and position penalty (:func:`tick_cost`).
    """

    controller: CircuitController
    env: cp.CartpoleEnv
    ticks: int
    start_angles: jax.Array
    penalty_weight: float

    @classmethod
    def build(
        cls,
        scenes: int = 8,
        seed: int = 0,
        ticks: int = cp.SUCCESS_TICKS,
        penalty_weight: float = 0.5,
        start_angle_rad: float = cp.START_ANGLE_RAD,
    ) -> CartpoleTask:
        """The task with ``scenes`` training start angles from ``seed`` (:func:`training_angles`).

        Raises:
            ValueError: ``scenes`` or ``ticks`` below 1, or ``start_angle_rad`` outside
                [0, ANGLE_LIMIT_RAD).
        """
        if scenes < 1 or ticks < 1:
            raise ValueError(f"scenes and ticks must be >= 1, got {scenes} and {ticks}")
        env = cp.make_env(start_angle_rad)
        angles = training_angles(scenes, seed, start_angle_rad)
        return cls(make_controller(), env, int(ticks), angles, float(penalty_weight))

    # ---- the optimiser's view ------------------------------------------------------------------
    @property
    def params(self) -> CircuitParams:
        """The compiled parameter template (its dtype is the vector's)."""
        return self.controller.params

    @property
    def dim(self) -> int:
        return count_trainable(self.controller.mask)

    def initial_vector(self) -> jax.Array:
        """The design's own weights (all 1), shape (dim,)."""
        return ravel_trainable(self.controller.params, self.controller.mask)

    def _params(self, x: jax.Array) -> CircuitParams:
        return unravel_trainable(x, self.controller.params, self.controller.mask)

    def _vector(self, x: Any) -> jax.Array:
        return jnp.asarray(np.asarray(x), self.controller.params.w.dtype)

    def cost(self, x: jax.Array) -> jax.Array:
        """Mean over the training start states of the episode cost (module docstring)."""
        params = self._params(x)

        def one(angle):
            state = cp.reset_angle(self.env, angle)
            out = closed_loop(
                self.env, self.controller, params, state, self.ticks, self.penalty_weight
            )
            return out.score / self.ticks

        return jnp.mean(jax.vmap(one)(self.start_angles))

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, shape (pop, dim) -> (pop,) (vmap over particles and scenes)."""
        return finite_cost(jax.vmap(self.cost)(population))

    def to_circuit(self, x: Any) -> Circuit:
        """The controller circuit with trainable values ``x``."""
        return params_to_circuit(self.controller.circuit, self._params(self._vector(x)))

    # ---- evaluation ----------------------------------------------------------------------------
    @functools.cached_property
    def _evaluator(self):
        """A jitted ``(x (dim,), keys (scenes,)) -> per-scene metrics`` of whole episodes."""

        @jax.jit
        def run(x, keys):
            params = self._params(x)

            def one(key):
                start = cp.reset(self.env, key)
                out = closed_loop(
                    self.env, self.controller, params, start, cp.SUCCESS_TICKS, record=True
                )
                obs = out.record["obs"]
                return {
                    **cp.episode_metrics(out.state),
                    "start_angle_rad": start.obs[cp.obs_index("angle_rad")],
                    "max_abs_angle_rad": jnp.max(jnp.abs(obs[:, cp.obs_index("angle_rad")])),
                    "max_abs_angle_rad_after_2s": jnp.max(
                        jnp.abs(obs[CAUGHT_TICKS:, cp.obs_index("angle_rad")])
                    ),
                    "max_abs_x_m": jnp.max(jnp.abs(obs[:, cp.obs_index("x_m")])),
                }

            return jax.vmap(one)(keys)

        return run

    def scene_metrics(self, x: Any, scenes: int, seed: int) -> dict[str, np.ndarray]:
        """Per-scene metrics of whole episodes (:data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS`
        ticks) of ``x`` from ``scenes`` start states drawn i.i.d. from ``seed``."""
        keys = jax.random.split(jax.random.key(seed), scenes)
        return {k: np.asarray(v) for k, v in self._evaluator(self._vector(x), keys).items()}

    SCENES = ("balance",)
    SIMULATORS = ("mjx",)

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """Success figures of ``x`` on ``scenes`` held-out start states drawn from ``seed``.

        Returns a JSON-ready dict: ``success_rate`` (episodes that never failed in
        :data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS` ticks), ``success_ci95`` (Wilson),
        ``mean_ticks_balanced``, the largest |angle| (rad; over the whole episode, which includes
        the start, and after :data:`CAUGHT_TICKS`) and |x| (m) reached by the successful episodes
        (how far from the limits they stay), ``scenes``, ``seed``, the device and the package
        versions.
        """
        options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES)
        m = self.scene_metrics(x, scenes, seed)
        ok = ~m["failed"]
        k = int(ok.sum())
        lo, hi = wilson_interval(k, scenes)
        return {
            "task": "cartpole",
            "scenes": int(scenes),
            "seed": int(seed),
            "ticks": cp.SUCCESS_TICKS,
            "successes": k,
            "success_rate": k / scenes,
            "success_ci95": [round(lo, 4), round(hi, 4)],
            "mean_ticks_balanced": float(m["ticks_balanced"].mean()),
            "max_abs_angle_rad_success": float(m["max_abs_angle_rad"][ok].max()) if k else None,
            "max_abs_angle_rad_after_2s_success": (
                float(m["max_abs_angle_rad_after_2s"][ok].max()) if k else None
            ),
            "max_abs_x_m_success": float(m["max_abs_x_m"][ok].max()) if k else None,
            **run_record(),
        }

    @functools.cached_property
    def _episode(self):
        @jax.jit
        def run(x, angle):
            state = cp.reset_angle(self.env, angle)
            out = closed_loop(
                self.env, self.controller, self._params(x), state, cp.SUCCESS_TICKS, record=True
            )
            return out.record, cp.episode_metrics(out.state)

        return run

    def episode(self, x: Any, angle_rad: float) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """One whole episode of ``x`` from ``angle_rad``: (per-tick record, final metrics)."""
        traj, metrics = self._episode(self._vector(x), jnp.float32(angle_rad))
        return {k: np.asarray(v) for k, v in traj.items()}, {
            k: np.asarray(v).item() for k, v in metrics.items()
        }

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png`` (angle, position, force) and ``commands.png`` of one episode from the
        start state of ``reset(key(seed))``."""
        options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES)
        angle = float(cp.start_angle(self.env, jax.random.key(seed)))
        return self._figures(x, angle, Path(out_dir), f"start state of seed {seed}")

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """Episode and command-neuron plots of ``x`` from the training start farthest from upright."""
        angles = np.asarray(self.start_angles)
        self._figures(x, float(angles[np.argmax(np.abs(angles))]), Path(run_dir), title)

    def _figures(self, x: Any, angle: float, out_dir: Path, title: str) -> list[Path]:
        from wormjax.tasks.cartpole.viz import plot_episode
        from wormjax.viz.controller import plot_command_neurons

        traj, metrics = self.episode(x, angle)
        title = (
            f"{title}: start {angle:+.3f} rad, balanced {metrics['ticks_balanced']} / "
            f"{cp.SUCCESS_TICKS} ticks"
        )
        return [
            plot_episode(traj, out_dir / "episode.png", title=title),
            plot_command_neurons(traj, self.controller, out_dir / "commands.png", title=title),
        ]
