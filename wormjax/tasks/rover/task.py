"""The rover parking task: the controller's trainable weights as one vector, its cost in MJX on
randomised training scenes, and its evaluation on either simulator.

Training (:meth:`RoverParkingTask.population_cost`): every particle drives whole episodes (search,
then parking) from the start of ``scenes`` training scenes drawn from the experiment's seed
(:data:`~wormjax.tasks.rover.street.TRAIN_RANGES`, the train stream of
:func:`~wormjax.tasks.rover.street.scene_key`) in MJX; its cost is the mean over the scenes of
:func:`episode_cost` of the final state. Evaluation (:meth:`RoverParkingTask.evaluate`) draws
test scenes (:data:`~wormjax.tasks.rover.street.TEST_RANGES`, the test stream) of any seed and runs
them on MJX or MuJoCo's C engine.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import Circuit
from wormjax.circuit.compiled import (
    CircuitParams,
    params_to_circuit,
    ravel_trainable,
    unravel_trainable,
)
from wormjax.controllers.base import CircuitController, circuit_policy
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.base import EvalOptions, WholeVector, finite_cost
from wormjax.tasks.rover import env as rv
from wormjax.tasks.rover.controller import controller_sizes, make_rover_controller
from wormjax.tasks.rover.episodes import (
    AVOIDANCE_APPEAR_TICKS,
    AVOIDANCE_REMOVE_TICKS,
    EPISODE_TICKS,
    SCENE_KINDS,
    SIMULATORS,
    avoidance_summary,
    run_avoidance,
    run_episodes,
    summary,
)
from wormjax.tasks.rover.street import TEST_RANGES, TRAIN_RANGES, Scene, draw_scenes, scene_key

__all__ = [
    "HEADING_COST_PER_RAD",
    "OUTSIDE_COST",
    "CONTACT_COST",
    "episode_cost",
    "RoverParkingTask",
]

HEADING_COST_PER_RAD = 0.5
"""Cost of a final heading error, per rad (10 deg costs about as much as 9 cm)."""
OUTSIDE_COST = 0.3
"""Cost of a final pose with a chassis corner outside the spot."""
CONTACT_COST = 1.0
"""Cost of a contact with a car or the curb (the episode ends there)."""


def episode_cost(state: rv.EnvState) -> jax.Array:
    """The cost of one episode's final state: position error (m) + HEADING_COST_PER_RAD x heading
    error (rad) + OUTSIDE_COST if a corner is outside the spot + CONTACT_COST on contact."""
    s = rv.success(state)
    return (
        s["position_error_m"]
        + HEADING_COST_PER_RAD * jnp.deg2rad(s["heading_error_deg"])
        + OUTSIDE_COST * (~s["corners_in_spot"]).astype(jnp.float32)
        + CONTACT_COST * s["contact"].astype(jnp.float32)
    )


NOT_STOPPED_COST = 0.5
"""Cost of an avoidance episode in which the rover never came to rest while the obstacle was there."""


def avoidance_cost(state: rv.EnvState, removed: bool) -> jax.Array:
    """The cost of one avoidance episode's final state: CONTACT_COST on contact, NOT_STOPPED_COST
    if the rover never stopped for the obstacle, and, if the obstacle was taken away, the parking
    :func:`episode_cost` of where it ended (without a second contact charge)."""
    contact = state.contact.astype(jnp.float32)
    cost = CONTACT_COST * contact + NOT_STOPPED_COST * (~state.stopped).astype(jnp.float32)
    if removed:
        cost = cost + episode_cost(state) - CONTACT_COST * contact
    return cost


def _record_tick(state, v_mv, obs, action):
    return {"pose": state.pose, "obs": obs, "action": action, "v_mv": v_mv}


@dataclass(frozen=True, eq=False)
class RoverParkingTask(WholeVector):
    """The rover controller's trainable weights (:func:`make_rover_controller`) and costs of them.

    Attributes:
        controller: The compiled controller.
        env: The MJX street of the training scenes.
        scenes: The training scenes (batched :class:`~wormjax.tasks.rover.street.Scene`).
        ticks: Control ticks an episode runs.
        avoidance: The avoidance training scenes, ``(removed, stays)``: two batched scene sets
            (the obstacle taken away after ``AVOIDANCE_REMOVE_TICKS``, or left), or None.
    """

    controller: CircuitController
    env: rv.RoverEnv
    scenes: Scene
    ticks: int
    avoidance: tuple[Scene, Scene] | None = None

    @classmethod
    def build(
        cls, scenes: int = 8, seed: int = 0, ticks: int = EPISODE_TICKS, avoidance_scenes: int = 0
    ) -> RoverParkingTask:
        """``scenes`` parking and ``avoidance_scenes`` avoidance training scenes (at least 2, an
        even number: half with the obstacle taken away) from the train stream of ``seed``."""
        if scenes < 1 or ticks < 1:
            raise ValueError(f"scenes and ticks must be >= 1, got {scenes} and {ticks}")
        if avoidance_scenes < 0 or avoidance_scenes % 2:
            raise ValueError(f"avoidance_scenes must be even and >= 0, got {avoidance_scenes}")
        key = scene_key(seed, "train")
        drawn = draw_scenes(key, scenes, TRAIN_RANGES, rv.CTRL_DT_S)
        avoidance = None
        if avoidance_scenes:
            both = draw_scenes(
                jax.random.fold_in(key, 1), avoidance_scenes, TRAIN_RANGES, rv.CTRL_DT_S
            )
            half = avoidance_scenes // 2
            avoidance = tuple(jax.tree.map(lambda a, s=s: a[s], both)
                              for s in (slice(0, half), slice(half, None)))  # fmt: skip
        env = rv.make_env(TRAIN_RANGES)
        return cls(make_rover_controller(), env, drawn, int(ticks), avoidance)

    @functools.cached_property
    def _avoidance_envs(self) -> tuple[rv.RoverEnv, rv.RoverEnv]:
        """The MJX streets of the avoidance scenes: (obstacle taken away, obstacle stays)."""
        return (
            rv.make_env(TRAIN_RANGES, AVOIDANCE_APPEAR_TICKS, AVOIDANCE_REMOVE_TICKS),
            rv.make_env(TRAIN_RANGES, AVOIDANCE_APPEAR_TICKS, -1),
        )

    # ---- the optimiser's view ------------------------------------------------------------------
    @property
    def params(self) -> CircuitParams:
        """The compiled parameter template (its dtype is the vector's)."""
        return self.controller.params

    @property
    def dim(self) -> int:
        return int(ravel_trainable(self.controller.params, self.controller.mask).shape[0])

    def initial_vector(self) -> jax.Array:
        """The design's own weights, shape (dim,)."""
        return ravel_trainable(self.controller.params, self.controller.mask)

    def params_of(self, x: jax.Array) -> CircuitParams:
        """The compiled parameters with trainable values ``x``."""
        return unravel_trainable(x, self.controller.params, self.controller.mask)

    def policy(self, x: Any):
        """The controller with trainable values ``x`` as a :class:`~wormjax.rollout.Policy`."""
        return circuit_policy(self.controller, self.params_of(jnp.asarray(x, self.dtype)))

    def _episode(self, env: rv.RoverEnv, x: jax.Array, scene: Scene, ticks: int, record=None):
        sim = Simulator(reset=None, step=functools.partial(rv.step, env))
        return rollout(sim, self.policy(x), rv.reset(env, scene), ticks, record=record)

    def cost(self, x: jax.Array) -> jax.Array:
        """Mean cost of ``x`` over the training scenes (MJX): :func:`episode_cost` of each parking
        scene and :func:`avoidance_cost` of each avoidance scene, every scene weighing the same."""
        final = jax.vmap(lambda s: self._episode(self.env, x, s, self.ticks).state)(self.scenes)
        costs = [jax.vmap(episode_cost)(final)]
        if self.avoidance is not None:
            for env, scenes, removed in zip(self._avoidance_envs, self.avoidance, (True, False)):
                ticks = self.ticks + AVOIDANCE_REMOVE_TICKS
                end = jax.vmap(lambda s, env=env: self._episode(env, x, s, ticks).state)(scenes)
                costs.append(jax.vmap(lambda st, r=removed: avoidance_cost(st, r))(end))
        return jnp.mean(jnp.concatenate(costs))

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, (pop, dim) -> (pop,) (vmapped over particles and scenes)."""
        return finite_cost(jax.vmap(self.cost)(population))

    def to_circuit(self, x: Any) -> Circuit:
        """The controller circuit with trainable values ``x``."""
        return params_to_circuit(
            self.controller.circuit, self.params_of(jnp.asarray(np.asarray(x), self.dtype))
        )

    # ---- evaluation ----------------------------------------------------------------------------
    @functools.cached_property
    def test_env(self) -> rv.RoverEnv:
        """The street of the test scenes (:data:`~wormjax.tasks.rover.street.TEST_RANGES`)."""
        return rv.make_env(TEST_RANGES)

    @functools.cached_property
    def _mjx_metrics(self):
        """Jitted ``(x, scenes) -> per-scene metrics`` of whole MJX test episodes (any vector)."""
        env = self.test_env

        @jax.jit
        def run(x, scenes):
            final = jax.vmap(lambda s: self._episode(env, x, s, EPISODE_TICKS).state)(scenes)
            return jax.vmap(rv.episode_metrics)(final)

        return run

    def scene_metrics(self, x: Any, scenes: Scene, simulator: str = "mjx") -> dict[str, np.ndarray]:
        """Per-scene :func:`~wormjax.tasks.rover.env.episode_metrics` of whole parking episodes of
        ``x`` on ``simulator`` (``"mjx"`` or ``"mujoco"``)."""
        x = jnp.asarray(np.asarray(x), self.dtype)
        if simulator == "mjx":
            return {k: np.asarray(v) for k, v in self._mjx_metrics(x, scenes).items()}
        metrics, _ = run_episodes(self.test_env, self.policy(x), scenes, simulator, EPISODE_TICKS)
        return metrics

    SCENES = SCENE_KINDS
    SIMULATORS = SIMULATORS

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """Whole episodes of ``x`` on ``scenes`` test scenes of ``seed`` (parking or avoidance, MJX
        or the C engine): :func:`~wormjax.tasks.rover.episodes.summary` /
        ``avoidance_summary``, with the network's size; ``options.per_scene`` names a file for one
        JSON line a scene."""
        scene_kind = options.pick("scene", self.SCENES)
        simulator = options.pick("simulator", self.SIMULATORS)
        drawn = draw_scenes(scene_key(seed, "test"), scenes, TEST_RANGES, rv.CTRL_DT_S)
        x = jnp.asarray(np.asarray(x), self.dtype)
        if scene_kind == "avoidance":
            metrics = run_avoidance(TEST_RANGES, self.policy(x), drawn, simulator)
            out = avoidance_summary(metrics, TEST_RANGES)
        else:
            metrics = self.scene_metrics(x, drawn, simulator)
            out = summary(metrics, TEST_RANGES)
        if options.per_scene:
            write_per_scene(options.per_scene, metrics)
        return {
            "seed": int(seed),
            "split": "test",
            "scene": scene_kind,
            "simulator": simulator,
            **out,
            **controller_sizes(self.controller),
        }

    def episode(self, x: Any, scene: Scene) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """One whole MJX episode of ``x`` in ``scene`` (unbatched): metrics and the per-tick record
        (``pose``, ``obs``, ``action``, ``v_mv``)."""
        out = self._record_episode(jnp.asarray(np.asarray(x), self.dtype), scene)
        metrics, rec = out
        return {k: float(v) for k, v in metrics.items()}, {k: np.asarray(v) for k, v in rec.items()}

    @functools.cached_property
    def _record_episode(self):
        @jax.jit
        def run(x, scene):
            out = self._episode(self.env, x, scene, EPISODE_TICKS, record=_record_tick)
            return rv.episode_metrics(out.state), out.record

        return run

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png``, ``commands.png`` and ``episode.gif`` of the first test scene of
        ``seed``, on MJX or the C engine (``options.simulator``)."""
        from wormjax.tasks.rover.viz import animate_episode, plot_episode
        from wormjax.viz.controller import plot_command_neurons

        simulator = options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES[:1])
        scenes = draw_scenes(scene_key(seed, "test"), 1, TEST_RANGES, rv.CTRL_DT_S)
        scene = jax.tree.map(lambda a: a[0], scenes)
        if simulator == "mjx":
            metrics, rec = self.episode(x, scene)
        else:
            x = jnp.asarray(np.asarray(x), self.dtype)
            m, r = run_episodes(self.test_env, self.policy(x), scenes, simulator, EPISODE_TICKS,
                                record=True)  # fmt: skip
            metrics = {k: float(v[0]) for k, v in m.items()}
            rec = {k: v[0] for k, v in r.items()} | {"v_mv": r["policy"][0]}
        title = (
            f"test scene of seed {seed} ({simulator}): {metrics['position_error_m']:.3f} m, "
            f"{metrics['heading_error_deg']:.1f} deg, parked {bool(metrics['parked'])}"
        )
        out_dir = Path(out_dir)
        return [
            plot_episode(rec, scene, out_dir / "episode.png", title=title),
            plot_command_neurons(rec, self.controller, out_dir / "commands.png", title=title),
            animate_episode(rec, scene, out_dir / "episode.gif", every=options.every),
        ]

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """Trajectory and command-neuron plots of ``x`` in the first training scene."""
        from wormjax.tasks.rover.viz import plot_episode
        from wormjax.viz.controller import plot_command_neurons

        scene = jax.tree.map(lambda a: a[0], self.scenes)
        _, rec = self.episode(x, scene)
        plot_episode(rec, scene, Path(run_dir) / "trajectory.png", title=title)
        plot_command_neurons(rec, self.controller, Path(run_dir) / "commands.png", title=title)


def write_per_scene(path: str | Path, metrics: dict[str, np.ndarray]) -> Path:
    """One JSON line a scene of per-scene ``metrics`` (numpy arrays of one length) into ``path``."""
    path = Path(path)
    n = len(next(iter(metrics.values())))
    with path.open("w") as f:
        for i in range(n):
            row = {k: np.asarray(v[i]).item() for k, v in metrics.items()}
            f.write(json.dumps({"scene": i, **row}, separators=(",", ":")) + "\n")
    return path
