"""The MJX arm task (issue 19; paper Sec. VIII): the joint-space pick-and-place controller
(:mod:`wormjax.tasks.arm.controller`) trained hierarchically, as the paper has it.

Stages (``task.stage``), each training part of one parameter vector (every trainable entry of the
controller: each chemical synapse's ``w``, ``mu`` and ``sigma``, each gap junction's ``w``; what
``best.npy`` holds, :meth:`MjxArmTask.full_vector`) with the rest held at the base (the previous
stage's result through ``task.init_params``, or the design's operator defaults):

* ``"motor"`` (the paper's second step, first here because the triggers read the servo neurons):
  the motor network in isolation, "move the arm to the desired position while its command neuron
  is active": the command neurons forced by the scripted phase, the kinematic surrogate in closed
  loop, the loss of :func:`wormjax.tasks.arm.stages.motor_loss`; the synapses into the servo,
  descent-gate, hold and motor neurons (``w``, ``mu``, ``sigma``). For ``optimizer.name =
  "gradient"`` (back-propagation through the closed loop).
* ``"triggers"``: the sensory-to-upper-interneuron circuit, "activate when the arm reaches the
  desired positions": the forced and the stacked loop on the surrogate,
  :func:`~wormjax.tasks.arm.stages.trigger_stage_loss`; the synapses into the triggers. Gradient too.
* ``"hold"`` (the ``grasp_holds`` design): the same surrogate cost as ``"kinematic"``, the memetic
  search on the hold synapses' weights alone (:func:`~wormjax.tasks.arm.stages.hold_mask`), the
  rest as trained.
* ``"kinematic"`` and ``"mjx"``: the stacked network, nothing forced, fine-tuned by the memetic
  search (Algorithm 2) on every synaptic weight (``w``; thresholds and slopes stay the supervised
  stages'), on the surrogate (a CPU's stage) or in MJX: the episode's trajectory cost
  (:mod:`wormjax.tasks.arm.env`) plus ``task.place_weight`` (:data:`PLACE_WEIGHT`) x the squared
  distance of the cube's final resting place from B, averaged over the training scenes.

The ``scenes`` training scenes are drawn from the experiment's seed on the ``train`` stream
(:func:`wormjax.tasks.scenes.scene_key`) with ``workspace_m`` squares; ``wormjax evaluate`` draws
its scenes on the ``test`` stream. Every stage's parameters go through
:func:`~wormjax.tasks.arm.stages.feasible` (conductances >= 0, slopes in range) before use, so a
search may step outside and the circuit stays a valid one.
"""

from __future__ import annotations

import dataclasses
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
    count_trainable,
    params_to_circuit,
    ravel_trainable,
    trainable_mask,
    transfer_params,
    unravel_trainable,
)
from wormjax.controllers.base import CircuitController, circuit_policy
from wormjax.rollout import Simulator, rollout
from wormjax.tasks.arm import env as E
from wormjax.tasks.arm.config import ArmTaskConfig
from wormjax.tasks.arm.controller import PRIMITIVES, arm_circuit, make_arm_controller
from wormjax.tasks.arm.episodes import run_episodes, scene_batch
from wormjax.tasks.arm.scenes import TEST_RANGES, TRAIN_RANGES, ArmScene, draw_scenes, scene_key
from wormjax.tasks.arm.stages import (
    feasible,
    forced_controller,
    hold_mask,
    motor_loss,
    motor_mask,
    trigger_mask,
    trigger_stage_loss,
)
from wormjax.tasks.arm.surrogate import surrogate_episode, surrogate_metrics
from wormjax.tasks.base import EvalOptions, finite_cost

__all__ = [
    "ARM_STAGES",
    "SIMULATORS",
    "WORKSPACES",
    "PLACE_WEIGHT",
    "MjxArmTask",
    "weight_mask",
    "command_order_ok",
    "episode_outcomes",
    "holds_design",
    "evaluate_arm",
]

ARM_STAGES = ("motor", "triggers", "kinematic", "hold", "mjx")
SIMULATORS = ("mujoco", "mjx", "surrogate")
"""``wormjax evaluate --simulator`` values: MuJoCo's C engine, MJX, the kinematic surrogate."""
WORKSPACES = {"pick_and_place": None, "workspace_10cm": 0.1, "workspace_20cm": 0.2,
              "workspace_30cm": 0.3}  # fmt: skip
"""``--scene`` values: the task's own workspace (``task.workspace_m``) or a square of that side."""
PLACE_WEIGHT = 1000.0
"""Weight of the final place error (m^2) in the fine-tuning cost: 3 cm off (the success radius)
adds 0.9, ten times the scripted manoeuvre's whole trajectory cost, 1.5 cm 0.23. At 100 the
fine-tuned controller (trajectory cost about 0.5) set the cube down 1.5-3 cm short of B in a
third of its C-engine episodes: the place error hardly counted against the trajectory's
(development seed 555, docs/mjx_arm.md)."""


def weight_mask(controller: CircuitController) -> CircuitParams:
    """Every synaptic weight (chemical ``w`` and gap junctions' ``w``) trainable, nothing else: the
    memetic fine-tuning's entries ("we fine-tuned all synaptic weights with Algorithm 2")."""
    c = controller.circuit
    only_w = c.with_synapses(
        dataclasses.replace(s, trainable=frozenset({"w"}) & s.trainable) for s in c.synapses
    )
    return trainable_mask(only_w)


def command_order_ok(controller: CircuitController, v_mv: np.ndarray, threshold_mv=-40.0) -> bool:
    """Whether the command neurons became active (above ``threshold_mv``) in the designed order,
    each after the previous one first did, every one of them (``v_mv``: (ticks, neurons))."""
    names = controller.structure.names
    firsts = []
    for p in PRIMITIVES:
        active = np.flatnonzero(np.asarray(v_mv)[:, names.index(p)] > threshold_mv)
        if active.size == 0:
            return False
        firsts.append(int(active[0]))
    return all(a < b for a, b in zip(firsts, firsts[1:]))


def episode_outcomes(task: MjxArmTask, x: Any, scenes: ArmScene, simulator: str = "mujoco"):
    """``(metrics, order)``: the per-scene metrics of ``task``'s stage vector ``x`` in ``scenes``
    on ``simulator`` (:meth:`MjxArmTask.episodes`) and whether each episode's command neurons
    activated in the designed order (:func:`command_order_ok`, a bool array)."""
    metrics, rec = task.episodes(x, scenes, simulator, record=True)
    return metrics, np.array([command_order_ok(task.controller, v) for v in rec["v_mv"]], bool)


def holds_design(full: Any) -> bool:
    """Whether the whole vector ``full`` is of the design with ``grasp_holds`` (850 entries, the
    shipped controller's since the calibration stage) rather than the plain one (808), by its
    length.

    Raises:
        ValueError: ``full`` is of neither design's length.
    """
    size = np.asarray(full).size
    sizes = {
        g: count_trainable(make_arm_controller(arm_circuit(grasp_holds=g)).mask)
        for g in (False, True)
    }
    if size not in sizes.values():
        raise ValueError(
            f"a vector of {size} entries: the arm's designs have {sorted(sizes.values())}"
        )
    return size == sizes[True]


def _base_params(controller: CircuitController, base: np.ndarray, grasp_holds: bool):
    """``controller``'s parameters with the whole vector ``base``: of its own design, or, with
    ``grasp_holds``, of the design without the hold synapses (carried over by name)."""
    total = count_trainable(controller.mask)
    params = controller.params
    if base.shape == (total,):
        return unravel_trainable(jnp.asarray(base, params.w.dtype), params, controller.mask)
    if grasp_holds:
        plain = make_arm_controller(arm_circuit())
        if base.shape == (count_trainable(plain.mask),):
            src = unravel_trainable(jnp.asarray(base, params.w.dtype), plain.params, plain.mask)
            return transfer_params(plain.circuit, src, controller.circuit, params)
    raise ValueError(f"the base vector has shape {base.shape}, need ({total},)")


def _ranges(workspace_m: float, split: str):
    base = TRAIN_RANGES if split == "train" else TEST_RANGES
    return dataclasses.replace(base, workspace_m=float(workspace_m))


@dataclass(frozen=True, eq=False)
class MjxArmTask:
    """One stage of the arm controller's training (module docstring).

    Attributes:
        controller: The compiled controller.
        stage: One of :data:`ARM_STAGES`.
        env: The environment (training ranges).
        scenes: The training scenes (batched :class:`~wormjax.tasks.arm.scenes.ArmScene`).
        base: The parameters the stage starts from (its untrained entries stay).
        stage_mask: Which entries this stage trains.
        weight_noise: Perturbations of the stage vector (draws, dim) a cost averages over (the
            first row zeros), or None (:class:`~wormjax.tasks.arm.config.ArmTaskConfig`).
        grasp_holds: Whether the design has ``grasp`` hold the joints
            (:func:`~wormjax.tasks.arm.controller.arm_circuit`).
        place_weight: Weight of the squared final place error (m^2) in the memetic stages' cost
            (default :data:`PLACE_WEIGHT`).
    """

    controller: CircuitController
    stage: str
    env: E.ArmEnv
    scenes: ArmScene
    base: CircuitParams
    stage_mask: CircuitParams
    weight_noise: jax.Array | None = None
    grasp_holds: bool = False
    place_weight: float = PLACE_WEIGHT

    @classmethod
    def build(
        cls,
        stage: str = "motor",
        scenes: int = 32,
        seed: int = 0,
        base: Any = None,
        workspace_m: float = 0.1,
        weight_noise_std: float = 0.0,
        noise_draws: int = 1,
        grasp_holds: bool = False,
        place_weight: float = PLACE_WEIGHT,
    ) -> MjxArmTask:
        """The task of ``stage``; ``base``: a whole parameter vector to start from (default: the
        design's operator defaults); ``weight_noise_std`` / ``noise_draws``: the memetic stages'
        cost over perturbed copies of the weights (:attr:`weight_noise`; drawn from ``seed``);
        ``grasp_holds``: the design with ``grasp`` holding the joints
        (:func:`~wormjax.tasks.arm.controller.arm_circuit`), whose ``base`` may also be a vector of
        the design without it (carried over, the added synapses at the operators' defaults);
        ``place_weight``: :attr:`place_weight`.

        Raises:
            ValueError: an unknown stage, or a base vector of the wrong length.
        """
        if stage not in ARM_STAGES:
            raise ValueError(f"stage must be one of {', '.join(ARM_STAGES)}, got {stage!r}")
        controller = make_arm_controller(arm_circuit(grasp_holds=grasp_holds))
        env = E.make_env(ranges=_ranges(workspace_m, "train"))
        params = controller.params
        if base is not None:
            params = _base_params(controller, np.asarray(base), grasp_holds)
        masks = {
            "motor": motor_mask,
            "triggers": trigger_mask,
            "kinematic": weight_mask,
            "hold": hold_mask,
            "mjx": weight_mask,
        }
        if stage == "hold" and not grasp_holds:
            raise ValueError("stage 'hold' trains the hold synapses: it needs grasp_holds")
        train = draw_scenes(scene_key(seed, "train"), scenes, env.ranges)
        mask = masks[stage](controller)
        noise = None
        if weight_noise_std > 0 and noise_draws > 1:
            if stage not in ArmTaskConfig.NOISY_STAGES:
                raise ValueError(
                    f"weight noise applies to the kinematic and mjx stages, not {stage!r}"
                )
            key = jax.random.fold_in(scene_key(seed, "train"), 0x5EED)
            draws = jax.random.normal(key, (noise_draws - 1, count_trainable(mask)), params.w.dtype)
            noise = jnp.concatenate([jnp.zeros_like(draws[:1]), weight_noise_std * draws])
        return cls(
            controller, stage, env, train, params, mask, noise, grasp_holds, float(place_weight)
        )

    # ---- the optimiser's view (wormjax.tasks.base.Task) ----------------------------------------
    @property
    def dtype(self) -> Any:
        return self.base.w.dtype

    @property
    def dim(self) -> int:
        return count_trainable(self.stage_mask)

    def params_of(self, x: Any) -> CircuitParams:
        """The controller's parameters with this stage's entries ``x`` (made feasible)."""
        x = jnp.asarray(x, self.dtype)
        return feasible(unravel_trainable(x, self.base, self.stage_mask))

    def initial_vector(self) -> jax.Array:
        """The base's entries of this stage, shape (dim,)."""
        return ravel_trainable(self.base, self.stage_mask)

    def full_vector(self, x: Any) -> np.ndarray:
        """The whole parameter vector with this stage's entries from ``x``."""
        return np.asarray(ravel_trainable(self.params_of(np.asarray(x)), self.controller.mask))

    def carry_over(self, full: Any) -> np.ndarray:
        """A whole vector of this design from ``full``: one of this design as it is, with
        :attr:`grasp_holds` also one of the design without the hold synapses (carried over, the
        added synapses at the operators' defaults).

        Raises:
            ValueError: ``full`` is neither.
        """
        params = _base_params(self.controller, np.asarray(full), self.grasp_holds)
        return np.asarray(ravel_trainable(params, self.controller.mask))

    def stage_vector(self, full: Any) -> jax.Array:
        """This stage's entries of a whole parameter vector."""
        full = jnp.asarray(np.asarray(full), self.dtype)
        params = unravel_trainable(full, self.base, self.controller.mask)
        return ravel_trainable(params, self.stage_mask)

    @functools.cached_property
    def _forced(self) -> CircuitController:
        # built outside any trace (its arrays are cached on the task and reused by later traces)
        with jax.ensure_compile_time_eval():
            return forced_controller(self.controller, self.env.config)

    def _episode_cost(self, metrics: dict[str, jax.Array]) -> jax.Array:
        return metrics["cost"] + self.place_weight * metrics["place_error_m"] ** 2

    def _surrogate_episode(self, params: CircuitParams, scene: ArmScene, record=None):
        return surrogate_episode(
            self.env, circuit_policy(self.controller, params), scene, record=record
        )

    def _mjx_episode(self, params: CircuitParams, scene: ArmScene):
        sim = Simulator(reset=None, step=functools.partial(E.step, self.env))
        out = rollout(
            sim,
            circuit_policy(self.controller, params),
            E.reset(self.env, scene),
            E.episode_ticks(self.env),
        )
        return E.episode_metrics(self.env, out.state)

    def cost(self, x: jax.Array) -> jax.Array:
        """This stage's cost of one vector, the mean over the training scenes (and over
        :attr:`weight_noise`'s perturbed copies, if any)."""
        if self.weight_noise is not None:
            return jnp.mean(jax.vmap(lambda n: self._cost(x + n))(self.weight_noise))
        return self._cost(x)

    def _cost(self, x: jax.Array) -> jax.Array:
        params = self.params_of(x)
        if self.stage == "motor":
            per = jax.vmap(lambda s: motor_loss(self._forced, self.env, params, s))(self.scenes)
        elif self.stage == "triggers":
            per = jax.vmap(
                lambda s: trigger_stage_loss(self.controller, self._forced, self.env, params, s)
            )(self.scenes)
        elif self.stage in ("kinematic", "hold"):

            def one(scene):
                out = self._surrogate_episode(params, scene)
                return self._episode_cost(surrogate_metrics(self.env, out.state))

            per = jax.vmap(one)(self.scenes)
        else:
            per = scene_batch(
                lambda s: self._episode_cost(self._mjx_episode(params, s)), self.scenes
            )
        return jnp.mean(per)

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, shape (pop, dim) -> (pop,)."""
        return finite_cost(jax.vmap(self.cost)(population))

    def to_circuit(self, x: Any) -> Circuit:
        """The controller circuit with this stage's entries ``x``."""
        return params_to_circuit(self.controller.circuit, self.params_of(np.asarray(x)))

    # ---- episodes ------------------------------------------------------------------------------
    def test_scenes(self, n: int, seed: int, workspace_m: float | None = None) -> ArmScene:
        """``n`` scenes of the ``test`` stream of ``seed`` (``workspace_m``: default the task's)."""
        side = self.env.ranges.workspace_m if workspace_m is None else workspace_m
        return draw_scenes(scene_key(seed, "test"), n, _ranges(side, "test"))

    def episodes(self, x: Any, scenes: ArmScene, simulator: str = "mujoco", record=False):
        """The whole controller (nothing forced) with this stage's entries ``x`` in ``scenes`` on
        ``simulator`` (:data:`SIMULATORS`): per-scene metrics (numpy) and, with ``record``, the
        per-tick ``obs``, ``grip``, ``obj`` and the potentials ``v_mv`` (scenes, ticks, ...).

        Raises:
            ValueError: an unknown simulator.
        """
        if simulator not in SIMULATORS:
            raise ValueError(f"simulator must be one of {', '.join(SIMULATORS)}, got {simulator!r}")
        params = self.params_of(np.asarray(x))
        if simulator != "surrogate":
            policy = circuit_policy(self.controller, params)
            metrics, rec = run_episodes(self.env, policy, scenes, simulator, record=record)
            if rec is not None:
                rec = {**{k: rec[k] for k in ("obs", "grip", "obj")}, "v_mv": rec["policy"]}
            return metrics, rec

        keep = lambda s, v, obs, a: {"obs": obs, "grip": s.grip, "obj": s.obj, "v_mv": v}  # noqa: E731

        def one(scene):
            out = self._surrogate_episode(params, scene, record=keep if record else None)
            return surrogate_metrics(self.env, out.state), out.record

        metrics, rec = jax.jit(jax.vmap(one))(scenes)
        metrics = {k: np.asarray(v) for k, v in metrics.items()}
        return metrics, (jax.tree.map(np.asarray, rec) if record else None)

    # ---- wormjax evaluate / render (wormjax.tasks.base.Evaluates) ------------------------------
    def _options(self, options: EvalOptions) -> tuple[float | None, str]:
        workspace = WORKSPACES[options.pick("scene", tuple(WORKSPACES))]
        return workspace, options.pick("simulator", SIMULATORS)

    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """:func:`evaluate_arm` on ``options.simulator`` (default MuJoCo's C engine) in the
        ``options.scene`` workspace; with ``options.per_scene`` one JSON line a scene there."""
        workspace, simulator = self._options(options)
        return evaluate_arm(self, x, scenes, seed, simulator, workspace, options.per_scene)

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png``, ``commands.png`` and ``episode.gif`` of the first test scene of
        ``seed``."""
        from wormjax.tasks.arm.viz import animate_arm_episode, plot_arm_episode
        from wormjax.viz.controller import plot_command_neurons

        workspace, simulator = self._options(options)
        scene = self.test_scenes(1, seed, workspace)
        metrics, rec = self.episodes(x, scene, simulator, record=True)
        traj = {k: v[0] for k, v in rec.items()}
        traj["place_a"] = np.asarray(scene.place_a[0])
        traj["place_b"] = np.asarray(scene.place_b[0])
        verdict = "placed" if metrics["success"][0] else "not placed"
        title = f"{simulator}, test scene of seed {seed}: {verdict}, "
        title += f"{metrics['place_error_m'][0]:.3f} m from B"
        out_dir = Path(out_dir)
        return [
            plot_arm_episode(traj, out_dir / "episode.png", title=title),
            plot_command_neurons(traj, self.controller, out_dir / "commands.png", title=title),
            animate_arm_episode(traj, out_dir / "episode.gif", every=options.every),
        ]

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """The command neurons' potentials in the first training scene, on the surrogate."""
        from wormjax.viz.controller import plot_command_neurons

        first = jax.tree.map(lambda a: a[:1], self.scenes)
        _, rec = self.episodes(x, first, "surrogate", record=True)
        traj = {k: v[0] for k, v in rec.items()}
        plot_command_neurons(traj, self.controller, Path(run_dir) / "commands.png", title=title)


def evaluate_arm(
    task: MjxArmTask,
    x: Any,
    scenes: int,
    seed: int,
    simulator: str = "mujoco",
    workspace_m: float | None = None,
    per_scene: str | None = None,
) -> dict[str, Any]:
    """The whole controller ``x`` (a stage vector of ``task``) in ``scenes`` test scenes of
    ``seed``: ``success_rate``, ``command_order_ok_rate`` (the fraction of all episodes whose
    command neurons activated in the designed order), ``mean_place_error_m``; with ``per_scene``
    one JSON line a scene (A, B, success, place error, order) in that file."""
    test = task.test_scenes(scenes, seed, workspace_m)
    metrics, order = episode_outcomes(task, x, test, simulator)
    success = np.asarray(metrics["success"], bool)
    if per_scene:
        with open(per_scene, "w") as f:
            for i in range(scenes):
                line = {
                    "scene": i,
                    "place_a": np.round(np.asarray(test.place_a[i]), 4).tolist(),
                    "place_b": np.round(np.asarray(test.place_b[i]), 4).tolist(),
                    "success": bool(success[i]),
                    "place_error_m": round(float(metrics["place_error_m"][i]), 4),
                    "command_order_ok": bool(order[i]),
                }
                f.write(json.dumps(line) + "\n")
    return {
        "scenes": int(scenes),
        "seed": int(seed),
        "split": "test",
        "simulator": simulator,
        "workspace_m": float(task.env.ranges.workspace_m if workspace_m is None else workspace_m),
        "success_rate": float(success.mean()),
        "command_order_ok_rate": float(order.mean()),
        "mean_place_error_m": float(np.asarray(metrics["place_error_m"]).mean()),
    }
