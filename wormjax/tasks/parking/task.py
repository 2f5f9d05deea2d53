"""The MJX parking task: the parking controller in closed loop with the MJX street (issue 5).

Two stages share one parameter vector (the trajectory circuit's trainable weights):

* ``"kinematic"``: the kinematic surrogate from the flag (:mod:`wormjax.tasks.parking.surrogate`: a
  unicycle through the MJX rover's measured (v, w) response); same Eq. 2 cost and reference. Cheap:
  it pre-trains on a CPU in minutes.
* ``"mjx"``: the controller and the MJX street (:mod:`wormjax.tasks.parking.env`), every particle on the
  same ``scenes`` training scenes (drawn once from the seed, so a particle's cost is a deterministic
  function of its vector); the cost is the mean over scenes of the Eq. 2 cost plus collision ticks.

:func:`closed_loop` is the one rollout both the training and the evaluation use.
"""

from __future__ import annotations

import dataclasses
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
    params_to_circuit,
    ravel_trainable,
    unravel_trainable,
)
from wormjax.controllers.base import circuit_policy
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.base import EvalOptions, WholeVector, finite_cost
from wormjax.tasks.parking.config import MjxParkingConfig
from wormjax.tasks.parking.controller import (
    DT_S,
    ParkingController,
    make_controller,
    settle,
)
from wormjax.tasks.parking.env import (
    EnvState,
    ParkingConfig,
    ParkingTask,
    episode_metrics,
    make_task,
    parked,
    reset,
)
from wormjax.tasks.parking.surrogate import (
    SURROGATE_NOMINAL,
    rover_response,
    surrogate_obs,
    surrogate_point_cost,
    surrogate_step,
    surrogate_variants,
)

__all__ = [
    "rover_response",
    "STAGES",
    "HOLD_TICKS",
    "manoeuvre_ticks",
    "episode_ticks",
    "street_simulator",
    "closed_loop",
    "kinematic_rollout",
    "surrogate_obs",
    "surrogate_step",
    "surrogate_point_cost",
    "SURROGATE_NOMINAL",
    "surrogate_variants",
    "MjxParkingTask",
    "evaluate_scenes",
]

HOLD_TICKS = 300
"""Ticks scored after the reference's end in training (against its last pose: stay parked)."""


STAGES = MjxParkingConfig.STAGES


def manoeuvre_ticks(env: ParkingTask) -> int:
    """Ticks scored from the flag on: the reference and ``HOLD_TICKS``."""
    return env.n_reference_points * env.config.reference_stride + HOLD_TICKS


def episode_ticks(env: ParkingTask) -> int:
    """Length of a whole episode: the search budget, then :func:`manoeuvre_ticks`."""
    return env.config.search_timeout_ticks + manoeuvre_ticks(env)


def street_simulator(env: ParkingTask) -> Simulator:
    """The MJX street as a :class:`~wormjax.rollout.Simulator`."""
    from wormjax.tasks.parking.env import step as env_step

    return Simulator(
        functools.partial(reset, env),
        functools.partial(env_step, env),
        metrics=functools.partial(episode_metrics, env),
    )


def _record_tick(s: EnvState, v, obs, action) -> dict[str, jax.Array]:
    return {"obs": s.obs, "action": action, "v_mv": v, "collisions": s.collisions}


def closed_loop(
    env: ParkingTask,
    controller: ParkingController,
    params: CircuitParams,
    state: EnvState,
    ticks: int,
    record: bool = False,
):
    """Run the controller on the environment for ``ticks`` control ticks (:func:`wormjax.rollout.rollout`).

    Returns ``(final EnvState, final potentials)``, and with ``record`` also a dict of per-tick
    arrays: ``obs`` (ticks, 17), ``action`` (ticks, 2), ``v_mv`` (ticks, neurons), ``collisions``.
    """
    # an episode that starts at the spot starts the network in its searching state
    v0 = settle(controller, params) if env.config.start_at_spot else None
    out = rollout(
        street_simulator(env),
        circuit_policy(controller, params, v0),
        state,
        ticks,
        record=_record_tick if record else None,
    )
    return (out.state, out.policy_state, out.record) if record else (out.state, out.policy_state)


def kinematic_rollout(
    controller: ParkingController,
    params: CircuitParams,
    reference: jax.Array,
    stride: int,
    ticks: int,
    record: bool = False,
    variant: jax.Array | None = None,
):
    """The kinematic surrogate from the flag (module docstring): returns the Eq. 2 cost, and with
    ``record`` the poses (ticks, 3). The network starts in its searching state (:func:`settle`).

    ``variant`` (shape (3,)): a perturbed surrogate for robust training: (yaw-rate factor,
    speed factor, sideways drift m per rad turned: the skid-steer base does not turn about its
    centre); default (1, 1, 0), the measured response itself."""
    variant = jnp.asarray(SURROGATE_NOMINAL) if variant is None else variant
    dtype = params.w.dtype
    surrogate = Simulator(
        reset=None,
        step=lambda pose, action: surrogate_step(pose, action, variant, DT_S),
        observe=surrogate_obs,
    )
    out = rollout(
        surrogate,
        circuit_policy(controller, params, settle(controller, params)),
        jnp.zeros((3,), dtype),
        ticks,
        score=lambda pose, k: surrogate_point_cost(pose, k + 1, reference, stride),
        record=(lambda pose, v, obs, action: pose) if record else None,
        score_dtype=dtype,
    )
    return (out.score, out.record) if record else out.score


@dataclass(frozen=True, eq=False)
class MjxParkingTask(WholeVector):
    """The parking controller's trainable weights as one vector, and costs of it.

    Attributes:
        controller: The compiled controller.
        env: The MJX street (its config as built for ``stage``).
        stage: ``"kinematic"`` or ``"mjx"``.
        ticks: Control ticks a rollout runs.
        scene_keys: The training scenes' reset keys (``"mjx"`` stage), shape (scenes,) keys.
        variants: The surrogate variants (``"kinematic"`` stage), shape (scenes, 3): the measured
            response first, then perturbed ones (:func:`surrogate_variants`).
    """

    controller: ParkingController
    env: ParkingTask
    stage: str
    ticks: int
    scene_keys: jax.Array
    variants: jax.Array

    @classmethod
    def build(
        cls,
        stage: str = "mjx",
        scenes: int = 4,
        seed: int = 0,
        ticks: int = 0,
        config: ParkingConfig | None = None,
    ) -> MjxParkingTask:
        """``ticks`` 0: the reference's length plus ``HOLD_TICKS`` from the flag (``start_at_spot``),
        or plus a search budget of ``search_timeout_ticks`` from the origin."""
        if stage not in STAGES:
            raise ValueError(f"stage must be one of {STAGES}, got {stage!r}")
        config = config or ParkingConfig(start_at_spot=True)
        env = make_task(config)
        if ticks <= 0:
            from_flag = config.start_at_spot or stage == "kinematic"
            ticks = manoeuvre_ticks(env) if from_flag else episode_ticks(env)
        keys = jax.random.split(jax.random.key(seed), scenes)
        return cls(
            make_controller(), env, stage, int(ticks), keys, surrogate_variants(scenes, seed)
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
        """The design's own weights (1.0 where the design rules gave no other), shape (dim,)."""
        return ravel_trainable(self.controller.params, self.controller.mask)

    def _params(self, x: jax.Array) -> CircuitParams:
        return unravel_trainable(x, self.controller.params, self.controller.mask)

    def cost(self, x: jax.Array) -> jax.Array:
        """Cost of one vector (mean over the training scenes for ``"mjx"``)."""
        params = self._params(x)
        if self.stage == "kinematic":
            return jnp.mean(
                jax.vmap(
                    lambda variant: kinematic_rollout(
                        self.controller,
                        params,
                        self.env.reference,
                        self.env.config.reference_stride,
                        self.ticks,
                        variant=variant,
                    )
                )(self.variants)
            )

        def one(key):
            state, _ = closed_loop(
                self.env, self.controller, params, reset(self.env, key), self.ticks
            )
            return state.cost

        return jnp.mean(jax.vmap(one)(self.scene_keys))

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, shape (pop, dim) -> (pop,) (vmap over particles and scenes)."""
        return finite_cost(jax.vmap(self.cost)(population))

    def to_circuit(self, x: Any) -> Circuit:
        """The controller circuit with trainable values ``x``."""
        x = jnp.asarray(np.asarray(x), self.controller.params.w.dtype)
        return params_to_circuit(self.controller.circuit, self._params(x))

    # ---- outputs -------------------------------------------------------------------------------
    def whole_episode_env(self, scene: str = "parking") -> ParkingTask:
        """The street as whole episodes see it: from the origin (no ``start_at_spot``), in ``scene``."""
        config = dataclasses.replace(self.env.config, start_at_spot=False, scene=scene)
        return dataclasses.replace(self.env, config=config)

    @functools.cached_property
    def _record(self):
        env = self.whole_episode_env()

        def run(x, key):
            params = self._params(x)
            state = reset(env, key)
            final, _, traj = closed_loop(
                env, self.controller, params, state, episode_ticks(env), record=True
            )
            return final, traj, episode_metrics(env, final)

        return jax.jit(run)

    def episode(
        self, x: Any, key: jax.Array
    ) -> tuple[dict[str, float], dict[str, np.ndarray], EnvState]:
        """One whole episode (search from the origin, then parking) of vector ``x`` in the scene of
        ``key``: (metrics, per-tick record, final state)."""
        final, traj, metrics = self._record(
            jnp.asarray(np.asarray(x), self.controller.params.w.dtype), key
        )
        return (
            {k: float(v) for k, v in metrics.items()},
            {k: np.asarray(v) for k, v in traj.items()},
            final,
        )

    @functools.cached_property
    def _evaluators(self) -> dict[str, Any]:
        """:meth:`evaluator`'s jitted functions by scene kind (held by this task, freed with it)."""
        return {}

    def evaluator(self, scene: str = "parking"):
        """A jitted ``(x (dim,), keys (scenes,)) -> per-scene episode metrics`` for whole episodes in
        ``scene`` scenes (compiled once per scene kind and batch size, any vector)."""
        if scene in self._evaluators:
            return self._evaluators[scene]
        env = self.whole_episode_env(scene)
        ticks = episode_ticks(env)

        @jax.jit
        def run(x, keys):
            params = self._params(x)

            def one(key):
                final, _ = closed_loop(env, self.controller, params, reset(env, key), ticks)
                return episode_metrics(env, final)

            return jax.vmap(one)(keys)

        self._evaluators[scene] = run
        return run

    # ---- wormjax evaluate / render (wormjax.tasks.base.Evaluates) ------------------------------
    SCENES = ("parking", "avoidance")
    SIMULATORS = ("mjx",)

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """:func:`evaluate_scenes` in ``options.scene`` scenes (default parking)."""
        options.pick("simulator", self.SIMULATORS)
        return evaluate_scenes(self, x, scenes, seed, scene=options.pick("scene", self.SCENES))

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png``, ``commands.png`` and ``episode.gif`` of one whole episode in MJX."""
        from wormjax.tasks.parking.viz import animate_episode, plot_parking_episode
        from wormjax.viz.controller import plot_command_neurons

        options.pick("simulator", self.SIMULATORS)
        options.pick("scene", self.SCENES[:1])
        metrics, traj, final = self.episode(x, jax.random.key(seed))
        title = (
            f"scene seed {seed}: position error {metrics['position_error_m']:.3f} m, "
            f"heading error {metrics['heading_error_deg']:.1f} deg"
        )
        return [
            plot_parking_episode(traj, self.env, final, out_dir / "episode.png", title=title),
            plot_command_neurons(traj, self.controller, out_dir / "commands.png", title=title),
            animate_episode(traj, self.env, final, out_dir / "episode.gif", every=options.every),
        ]

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """Trajectory and command-neuron plots of ``x`` in the first training scene."""
        from wormjax.tasks.parking.viz import plot_parking_episode
        from wormjax.viz.controller import plot_command_neurons

        metrics, traj, final = self.episode(x, self.scene_keys[0])
        plot_parking_episode(traj, self.env, final, run_dir / "trajectory.png", title=title)
        plot_command_neurons(traj, self.controller, run_dir / "commands.png", title=title)


def evaluate_scenes(
    task: MjxParkingTask, x: Any, scenes: int, seed: int, scene: str = "parking"
) -> dict[str, float]:
    """Whole episodes of ``x`` in ``scenes`` scenes drawn from ``seed`` (vmapped).

    Success in a ``"parking"`` scene: final position error < 0.10 m, heading error < 10 deg and no
    collision. In an ``"avoidance"`` scene (an obstacle across the reversing path): no collision,
    i.e. the rover stopped before the obstacle. Also returns the collision rate, the mean final
    errors (to the parking target) and the rate of episodes whose spot was flagged before the
    timeout.
    """
    run = task.evaluator(scene)
    x = jnp.asarray(np.asarray(x), task.controller.params.w.dtype)
    keys = jax.random.split(jax.random.key(seed), scenes)
    m = {k: np.asarray(v) for k, v in run(x, keys).items()}
    if scene == "avoidance":
        ok = ~m["collided"]
    else:
        ok = parked(m)
    return {
        "scenes": int(scenes),
        "seed": int(seed),
        "scene": scene,
        "success_rate": float(ok.mean()),
        "collision_rate": float(m["collided"].mean()),
        "mean_position_error_m": float(m["position_error_m"].mean()),
        "mean_heading_error_deg": float(m["heading_error_deg"].mean()),
        "flagged_rate": float(m["flagged"].mean()),
    }
