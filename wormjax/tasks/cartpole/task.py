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
success = never failed. ``--simulator mujoco`` runs the same evaluation and figures on MuJoCo's C
engine (:func:`host_closed_loop`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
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
from wormjax.envs.mujoco_engine import HostRollout, full_state, host_rollout
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.base import EvalOptions, WholeVector, finite_cost
from wormjax.tasks.cartpole import env as cp
from wormjax.tasks.cartpole.controller import make_controller
from wormjax.tasks.evaluation import run_record, wilson_interval

__all__ = [
    "CAUGHT_TICKS",
    "training_angles",
    "tick_cost",
    "simulator",
    "closed_loop",
    "host_closed_loop",
    "SIMULATORS",
    "wilson_interval",
    "run_record",
    "CartpoleTask",
]


SIMULATORS = ("mjx", "mujoco")
"""``--simulator`` values: MJX (default; one jitted scan) or MuJoCo's C engine
(:func:`host_closed_loop`)."""

HOST_THREADS = 0
"""Threads of ``mujoco.rollout``'s pool under the C engine (0: the calling thread, measured the
fastest for the cart-pole on 2 cores; docs/adding_a_task.md)."""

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


def host_closed_loop(
    env: cp.CartpoleEnv,
    controller: CircuitController,
    params: CircuitParams,
    angles: Any,
    ticks: int,
    penalty_weight: float = 0.0,
    record: bool = False,
    nthread: int = HOST_THREADS,
) -> HostRollout:
    """:func:`closed_loop` of a batch of scenes on MuJoCo's C engine
    (:func:`wormjax.envs.mujoco_engine.host_rollout`), the pole starting at rest at ``angles``
    (scenes,) rad: the same policy, observations, failure test, cost and record, batched over
    scenes (records (scenes, ticks, ...))."""
    sim, policy_of = _host_parts(env, controller)
    start = full_state(sim.model, *cp.start_physics(env, angles))
    return host_rollout(
        sim,
        policy_of,
        start,
        ticks,
        policy_params=params,
        score=_score_of(float(penalty_weight)),
        record=_record_tick if record else None,
        nthread=nthread,
    )


_HOST_PARTS: dict[tuple[int, int], tuple[Any, ...]] = {}


def _host_parts(env: cp.CartpoleEnv, controller: CircuitController) -> tuple[Any, Any]:
    """The C engine's simulator and ``params -> Policy`` of ``env`` and ``controller``, the same
    objects on every call, so :func:`~wormjax.envs.mujoco_engine.host_rollout` reuses its
    compiled ticks (its cache is keyed on the functions' identity)."""
    key = (id(env), id(controller))
    hit = _HOST_PARTS.get(key)
    if hit is None or hit[0] is not env or hit[1] is not controller:
        if len(_HOST_PARTS) >= 8:
            _HOST_PARTS.pop(next(iter(_HOST_PARTS)))
        hit = (
            env,
            controller,
            cp.host_simulator(env),
            functools.partial(circuit_policy, controller),
        )
        _HOST_PARTS[key] = hit
    return hit[2], hit[3]


@functools.lru_cache(maxsize=8)
def _score_of(penalty_weight: float):
    return lambda s, t: tick_cost(s, penalty_weight)


def _scene_figures(start_angle: jax.Array, final: cp.EnvState, obs: jax.Array) -> dict[str, Any]:
    """Per-scene figures of an episode from its start angle (rad), final state and observations
    (ticks, 4) (both simulators)."""
    angle, x = cp.obs_index("angle_rad"), cp.obs_index("x_m")
    return {
        **cp.episode_metrics(final),
        "start_angle_rad": start_angle,
        "max_abs_angle_rad": jnp.max(jnp.abs(obs[:, angle])),
        "max_abs_angle_rad_after_2s": jnp.max(jnp.abs(obs[CAUGHT_TICKS:, angle])),
        "max_abs_x_m": jnp.max(jnp.abs(obs[:, x])),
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
                return _scene_figures(
                    start.obs[cp.obs_index("angle_rad")], out.state, out.record["obs"]
                )

            return jax.vmap(one)(keys)

        return run

    @functools.cached_property
    def _start_angles(self):
        return jax.jit(jax.vmap(functools.partial(cp.start_angle, self.env)))

    @functools.cached_property
    def _host_figures(self):
        return jax.jit(jax.vmap(_scene_figures))

    def _host_episodes(self, x: Any, angles: Any) -> HostRollout:
        """Whole recorded episodes of ``x`` on the C engine from ``angles`` (scenes,) rad."""
        params = jax.jit(self._params)(self._vector(x))
        return host_closed_loop(
            self.env, self.controller, params, angles, cp.SUCCESS_TICKS, record=True
        )

    def scene_metrics(
        self, x: Any, scenes: int, seed: int, simulator: str = "mjx"
    ) -> dict[str, np.ndarray]:
        """Per-scene metrics of whole episodes (:data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS`
        ticks) of ``x`` from ``scenes`` start states drawn i.i.d. from ``seed``, on ``simulator``
        (:data:`SIMULATORS`; the same start states on both)."""
        keys = jax.random.split(jax.random.key(seed), scenes)
        if simulator == "mjx":
            out = self._evaluator(self._vector(x), keys)
        else:
            angles = self._start_angles(keys)
            run = self._host_episodes(x, angles)
            out = self._host_figures(angles, run.state, run.record["obs"])
        return {k: np.asarray(v) for k, v in out.items()}

    SCENES = ("balance",)
    SIMULATORS = SIMULATORS

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """Success figures of ``x`` on ``scenes`` held-out start states drawn from ``seed``.

        Returns a JSON-ready dict: ``success_rate`` (episodes that never failed in
        :data:`~wormjax.tasks.cartpole.env.SUCCESS_TICKS` ticks), ``success_ci95`` (Wilson),
        ``mean_ticks_balanced``, the largest |angle| (rad; over the whole episode, which includes
        the start, and after :data:`CAUGHT_TICKS`) and |x| (m) reached by the successful episodes
        (how far from the limits they stay), ``scenes``, ``seed``, the device and the package
        versions, and ``simulator`` (``options.simulator``: ``mjx`` or ``mujoco``).
        """
        simulator = options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES)
        m = self.scene_metrics(x, scenes, seed, simulator)
        ok = ~m["failed"]
        k = int(ok.sum())
        lo, hi = wilson_interval(k, scenes)
        return {
            "task": "cartpole",
            "simulator": simulator,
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

    def episode(
        self, x: Any, angle_rad: float, simulator: str = "mjx"
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """One whole episode of ``x`` from ``angle_rad`` on ``simulator`` (:data:`SIMULATORS`):
        (per-tick record, final metrics)."""
        if simulator == "mjx":
            traj, metrics = self._episode(self._vector(x), jnp.float32(angle_rad))
        else:
            run = self._host_episodes(x, [angle_rad])
            traj = jax.tree.map(lambda a: a[0], run.record)
            metrics = cp.episode_metrics(jax.tree.map(lambda a: a[0], run.state))
        return {k: np.asarray(v) for k, v in traj.items()}, {
            k: np.asarray(v).item() for k, v in metrics.items()
        }

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png`` (angle, position, force) and ``commands.png`` of one episode from the
        start state of ``reset(key(seed))``, on ``options.simulator`` (``mjx`` or ``mujoco``)."""
        simulator = options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES)
        angle = float(cp.start_angle(self.env, jax.random.key(seed)))
        title = f"start state of seed {seed} ({simulator})"
        return self._figures(x, angle, Path(out_dir), title, simulator)

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """Episode and command-neuron plots of ``x`` from the training start farthest from upright."""
        angles = np.asarray(self.start_angles)
        self._figures(x, float(angles[np.argmax(np.abs(angles))]), Path(run_dir), title)

    def _figures(
        self, x: Any, angle: float, out_dir: Path, title: str, simulator: str = "mjx"
    ) -> list[Path]:
        from wormjax.tasks.cartpole.viz import plot_episode
        from wormjax.viz.controller import plot_command_neurons

        traj, metrics = self.episode(x, angle, simulator)
        title = (
            f"{title}: start {angle:+.3f} rad, balanced {metrics['ticks_balanced']} / "
            f"{cp.SUCCESS_TICKS} ticks"
        )
        return [
            plot_episode(traj, out_dir / "episode.png", title=title),
            plot_command_neurons(traj, self.controller, out_dir / "commands.png", title=title),
        ]
