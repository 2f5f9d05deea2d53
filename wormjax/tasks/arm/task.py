"""The MJX arm task: the pick-and-place controller's weights trained hierarchically (paper Sec. VIII).

Stages (``task.stage``), each training part of one weight vector (every synapse weight of
:func:`wormjax.tasks.arm.grip_controller.arm_circuit`) with the rest held at a base vector (the previous
stage's result, ``task.init_params``, or the design's weights):

* ``"triggers"``: the synapses into the upper interneurons. Open loop: the sensors replay the
  scripted manoeuvre in the kinematic surrogate (:mod:`wormjax.tasks.arm.grip_surrogate`) and each
  trigger should be active (potential -20 mV) exactly when its condition holds (the grip at A,
  the cube held, the grip lifted, the grip at B; ``t_start`` always): the squared error of the
  normalised potentials, averaged over active and inactive ticks separately (:func:`balanced_error`). "Activate when the arm reaches a target."
* ``"commands"``: the synapses into the triggers and the command neurons, open loop on the same replays: each
  command neuron should be active exactly during its primitive's phases of the scripted manoeuvre
  (:data:`PHASE_PRIMITIVE`). Not a stage of the paper's; it stacks the triggers onto the sequence
  before the whole circuit is fine-tuned.
* ``"motor"``: the synapses into the servo interneurons and the motor neurons. The command neurons
  are forced by the scripted manoeuvre's phase (active -20 mV, else -70 mV) and the circuit drives
  the surrogate: the trajectory cost of :mod:`wormjax.tasks.arm.grip_env`, plus the grip's squared distance to
  A and B at the ends of the scripted descents (weighted :data:`ARRIVAL_WEIGHT`: the triggers
  downstream need the grip at the target, within about a centimetre). "Move to the target while its
  command neuron is active."
* ``"kinematic"``: every synapse, the whole circuit in closed loop with the surrogate.
* ``"mjx"``: every synapse, the whole circuit in closed loop with the MJX arm (``"grip"`` mode);
  the cost is the mean over ``scenes`` fixed training scenes.

``scenes`` scenes are drawn from the seed for every stage (the same A and B in the surrogate and in
MJX). Vectors saved by the runner (``best.npy``) are always the whole weight vector
(``count_trainable(controller.mask)`` entries, :meth:`MjxArmTask.full_vector`), so stages chain
through ``task.init_params``.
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

from wormjax.circuit.circuit import Circuit, Role, SynapseType
from wormjax.circuit.compiled import (
    CircuitParams,
    count_trainable,
    params_to_circuit,
    ravel_trainable,
    trainable_mask,
    unravel_trainable,
)
from wormjax.controllers.base import CircuitController, build_controller, circuit_policy
from wormjax.rollout import Policy, Simulator, replay, rollout
from wormjax.tasks.arm import grip_env as arm
from wormjax.tasks.arm import kinematics
from wormjax.tasks.arm.config import ArmTaskConfig
from wormjax.tasks.arm.grip_controller import (
    INPUT_ENCODING,
    MOTOR_RANGES,
    MOTORS,
    PRIMITIVES,
    TRIGGERS,
    arm_sensors,
    make_arm_controller,
)
from wormjax.tasks.arm.grip_surrogate import surrogate_metrics, surrogate_reset, surrogate_step
from wormjax.tasks.arm.observations import (
    AT_GRASPED,
    AT_GRIP,
    AT_PLACE_A,
    AT_PLACE_B,
    AT_TIME,
    PLACE_A,
    PLACE_B,
    obs_index,
)
from wormjax.tasks.arm.stages import PHASE_PRIMITIVE, balanced_error
from wormjax.tasks.base import EvalOptions, finite_cost

__all__ = [
    "ARM_STAGES",
    "PHASE_PRIMITIVE",
    "MjxArmTask",
    "arm_closed_loop",
    "evaluate_arm",
    "command_order_ok",
    "balanced_error",
]


ARM_STAGES = ArmTaskConfig.STAGES
SIMULATORS = ("mjx", "surrogate")


ARRIVAL_PHASES = (("descend_a", obs_index(PLACE_A)), ("descend_b", obs_index(PLACE_B)))
"""The scripted phases at whose end the motor stage scores the grip's distance to A (B)."""
ARRIVAL_WEIGHT = 1000.0
"""Weight of the motor stage's arrival term, per m^2 (1 cm off adds 0.1, about the scripted
manoeuvre's whole trajectory cost)."""


def _stage_circuit(circuit: Circuit, posts: tuple[str, ...] | None) -> Circuit:
    """``circuit`` with only the synapses into ``posts`` trainable (all where None)."""
    if posts is None:
        return circuit
    keep = {circuit.index(p) for p in posts}

    def into(s):
        return s.post in keep or (s.kind == SynapseType.GAP_JUNCTION and s.pre in keep)

    return circuit.with_synapses(
        s if into(s) else dataclasses.replace(s, trainable=frozenset()) for s in circuit.synapses
    )


def _gates(circuit: Circuit) -> tuple[str, ...]:
    return tuple(
        circuit.neurons[i].name
        for i in circuit.neurons_with_role(Role.INTER)
        if circuit.neurons[i].name.startswith("g_")
    )


def _phase_commands(config: arm.ArmConfig, obs: jax.Array) -> jax.Array:
    """One-hot of the scripted primitive at the observation's time, shape (5,)."""
    t = jnp.round(obs[AT_TIME] / config.ctrl_dt_s).astype(jnp.int32)
    primitive = jnp.asarray(PHASE_PRIMITIVE)[kinematics.phase_index(config, t)]
    return jax.nn.one_hot(primitive, len(PRIMITIVES))


def _forced_commands_controller(controller: CircuitController, config) -> CircuitController:
    """The controller with its command neurons forced from the scripted phase (pulse inputs)."""
    c = controller.circuit
    for p in PRIMITIVES:
        c = c.replace_neuron(p, role=Role.PULSE)
    n = len(INPUT_ENCODING)
    encoding = {
        **INPUT_ENCODING,
        **{p: (n + i, 50.0, -70.0, np.inf) for i, p in enumerate(PRIMITIVES)},
    }

    def sensors(obs):
        return jnp.concatenate([arm_sensors(obs), _phase_commands(config, obs)])

    return build_controller(
        c,
        encoding,
        MOTOR_RANGES,
        4,
        dt_s=controller.dt_s,
        solver=controller.solver,
        sensors=sensors,
    )


def arm_closed_loop(
    controller, params, sim: Simulator, key, ticks: int, record: bool = False, score=None
):
    """The controller driving ``sim`` (the MJX arm or its surrogate) for ``ticks`` ticks from the
    scene of ``key`` (:func:`wormjax.rollout.rollout`): the final state; with ``record`` also
    per-tick ``obs``, ``v_mv`` and (MJX only) the actuator ``target``; with ``score`` (state ->
    scalar, applied after every tick) also the sum of the scores, kept in the carry (memory stays
    per rollout, not per tick)."""

    def keep(s, v, obs, action):
        out = {"obs": s.obs, "v_mv": v}
        if hasattr(s, "target"):  # the MJX arm's actuator targets (the surrogate has none)
            out["target"] = s.target
        return out

    out = rollout(
        sim,
        circuit_policy(controller, params),
        sim.reset(key),
        ticks,
        score=None if score is None else (lambda s, t: score(s)),
        record=keep if record else None,
    )
    if score is None:
        return (out.state, out.record) if record else out.state
    return (out.state, out.record, out.score) if record else (out.state, out.score)


def _trigger_labels(config: arm.ArmConfig, obs: jax.Array) -> jax.Array:
    """When each trigger should be active in a scripted episode, shape (ticks, 5) of 0/1."""
    grip, place_a, place_b = obs[:, AT_GRIP], obs[:, AT_PLACE_A], obs[:, AT_PLACE_B]
    at_a = jnp.linalg.norm(grip - place_a, axis=1) < 0.02
    held = obs[:, AT_GRASPED] > 0.5
    lifted = held & (grip[:, 2] - place_b[:, 2] > 0.05)
    at_b = jnp.linalg.norm(grip - place_b, axis=1) < 0.02
    return jnp.stack([jnp.ones_like(at_a), at_a, held, lifted, at_b], axis=1).astype(jnp.float32)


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


@dataclass(frozen=True, eq=False)
class MjxArmTask:
    """One stage of the arm controller's training (module docstring).

    Attributes:
        controller: The compiled controller (all synapses trainable).
        stage: One of :data:`ARM_STAGES`.
        config: The arm settings (``"grip"`` mode).
        ticks: Ticks of a rollout (the episode).
        scene_keys: The training scenes' keys, shape (scenes,).
        base: The compiled parameters the stage starts from (its untrained entries stay).
        stage_mask: Which entries this stage trains.
    """

    controller: CircuitController
    stage: str
    config: arm.ArmConfig
    ticks: int
    scene_keys: jax.Array
    base: CircuitParams
    stage_mask: CircuitParams

    @classmethod
    def build(cls, stage: str = "kinematic", scenes: int = 4, seed: int = 0, base=None):
        """``base``: a whole weight vector (every synapse weight) to start from (default: the
        design's weights)."""
        if stage not in ARM_STAGES:
            raise ValueError(f"stage must be one of {ARM_STAGES}, got {stage!r}")
        controller = make_arm_controller()
        config = arm.ArmConfig(action_mode="grip")
        circuit = controller.circuit
        posts = {
            "triggers": TRIGGERS,
            "commands": TRIGGERS + PRIMITIVES,
            "motor": _gates(circuit) + MOTORS,
        }.get(stage)
        stage_mask = trainable_mask(_stage_circuit(circuit, posts))
        params = controller.params
        if base is not None:
            base = jnp.asarray(np.asarray(base), params.w.dtype)
            total = count_trainable(controller.mask)
            if base.shape != (total,):
                raise ValueError(f"base vector has shape {base.shape}, need ({total},)")
            params = unravel_trainable(base, params, controller.mask)
        keys = jax.random.split(jax.random.key(seed), scenes)
        return cls(
            controller, stage, config, arm.episode_ticks_for(config), keys, params, stage_mask
        )

    # ---- the optimiser's view ------------------------------------------------------------------
    @property
    def params(self) -> CircuitParams:
        return self.base

    @property
    def dtype(self) -> Any:
        return self.base.w.dtype

    @property
    def dim(self) -> int:
        return count_trainable(self.stage_mask)

    def _params(self, x: jax.Array) -> CircuitParams:
        return unravel_trainable(x, self.base, self.stage_mask)

    def initial_vector(self) -> jax.Array:
        """The base's entries of this stage, shape (dim,)."""
        return ravel_trainable(self.base, self.stage_mask)

    def full_vector(self, x: Any) -> np.ndarray:
        """The whole weight vector (all synapses) with this stage's entries from ``x``."""
        x = jnp.asarray(np.asarray(x), self.base.w.dtype)
        return np.asarray(ravel_trainable(self._params(x), self.controller.mask))

    def stage_vector(self, full: Any) -> jax.Array:
        """This stage's entries of a whole weight vector."""
        full = jnp.asarray(np.asarray(full), self.base.w.dtype)
        return ravel_trainable(
            unravel_trainable(full, self.base, self.controller.mask), self.stage_mask
        )

    @functools.cached_property
    def _replay(self):
        """Scripted surrogate episodes of the training scenes: obs (scenes, ticks, 22), labels."""
        cfg = self.config

        scripted = Policy(
            init=lambda: None,
            step=lambda c, s: (
                c,
                kinematics.scripted_command(cfg, s.t, s.place_a, s.place_b, s.grip, s.gripper),
            ),
        )
        surrogate = Simulator(
            None,
            functools.partial(surrogate_step, cfg),
            observe=lambda s: s,  # the script reads the state itself
        )

        def one(key):
            obs = rollout(
                surrogate,
                scripted,
                surrogate_reset(cfg, key),
                self.ticks,
                record=lambda s, c, seen, action: s.obs,
            ).record
            return obs, _trigger_labels(cfg, obs)

        return jax.jit(jax.vmap(one))(self.scene_keys)

    @functools.cached_property
    def _forced(self) -> CircuitController:
        return _forced_commands_controller(self.controller, self.config)

    @functools.cached_property
    def _env(self) -> arm.ArmTask:
        return arm.make_task(self.config)

    def simulator(self, name: str) -> Simulator:
        """``"mjx"`` (the MJX arm, built on first use) or ``"surrogate"``."""
        if name not in SIMULATORS:
            raise ValueError(f"simulator must be one of {SIMULATORS}, got {name!r}")
        if name == "mjx":
            env = self._env
            return Simulator(
                functools.partial(arm.reset, env),
                functools.partial(arm.step, env),
                metrics=functools.partial(arm.episode_metrics, env),
            )
        cfg = self.config
        return Simulator(
            functools.partial(surrogate_reset, cfg),
            functools.partial(surrogate_step, cfg),
            metrics=functools.partial(surrogate_metrics, cfg),
        )

    def cost(self, x: jax.Array) -> jax.Array:
        """This stage's cost of one vector (mean over the training scenes)."""
        params = self._params(x)
        if self.stage in ("triggers", "commands"):
            obs, labels = self._replay
            names = self.controller.structure.names
            watched = TRIGGERS if self.stage == "triggers" else PRIMITIVES
            idx = jnp.asarray([names.index(n) for n in watched])
            if self.stage == "commands":
                labels = jax.vmap(jax.vmap(lambda o: _phase_commands(self.config, o)))(obs)

            def one(o, lab):
                policy = circuit_policy(self.controller, params)
                _, v = replay(policy, o, record=lambda v, ob, action: v[idx])
                return balanced_error(jnp.clip((v + 70.0) / 50.0, 0.0, 1.0), lab)

            return jnp.mean(jax.vmap(one)(obs, labels))
        if self.stage == "motor":
            return jnp.mean(jax.vmap(lambda k: self._motor_cost(params, k))(self.scene_keys))
        sim = self.simulator("mjx" if self.stage == "mjx" else "surrogate")
        final = jax.vmap(lambda k: arm_closed_loop(self.controller, params, sim, k, self.ticks))(
            self.scene_keys
        )
        return jnp.mean(final.cost)

    def _motor_cost(self, params: CircuitParams, key: jax.Array) -> jax.Array:
        """The motor stage's cost of one scene: the trajectory cost with the commands forced, plus
        :data:`ARRIVAL_WEIGHT` x the squared distance of the grip to A and to B at the ends of the
        scripted descents (:data:`ARRIVAL_PHASES`): the servo must arrive, not only come near."""
        end_s = {name: t for name, t, _, _ in kinematics.TIMELINE}
        dt = self.config.ctrl_dt_s
        ends = [(round(end_s[phase] / dt), target) for phase, target in ARRIVAL_PHASES]

        def arrival(s):
            return sum(
                jnp.where(s.t == tick, jnp.sum((s.obs[AT_GRIP] - s.obs[target]) ** 2), 0.0)
                for tick, target in ends
            )

        sim = self.simulator("surrogate")
        final, total = arm_closed_loop(self._forced, params, sim, key, self.ticks, score=arrival)
        return final.cost + ARRIVAL_WEIGHT * total

    def population_cost(self, population: jax.Array) -> jax.Array:
        """Costs of a population, shape (pop, dim) -> (pop,)."""
        return finite_cost(jax.vmap(self.cost)(population))

    def to_circuit(self, x: Any) -> Circuit:
        x = jnp.asarray(np.asarray(x), self.base.w.dtype)
        return params_to_circuit(self.controller.circuit, self._params(x))

    # ---- outputs -------------------------------------------------------------------------------
    def episode(self, x: Any, key: jax.Array, simulator: str = "surrogate"):
        """One episode of the whole controller: (metrics, record with ``obs``, ``v_mv``)."""
        params = self._params(jnp.asarray(np.asarray(x), self.base.w.dtype))
        sim = self.simulator(simulator)
        final, rec = jax.jit(
            lambda k: arm_closed_loop(self.controller, params, sim, k, self.ticks, True)
        )(key)
        metrics = sim.metrics(final)
        return {k: float(v) for k, v in metrics.items()}, {k: np.asarray(v) for k, v in rec.items()}

    # ---- wormjax evaluate / render (wormjax.tasks.base.Evaluates) ------------------------------
    def evaluate(self, x: Any, scenes: int, seed: int, options: EvalOptions) -> dict[str, Any]:
        """:func:`evaluate_arm` on ``options.simulator`` (default MJX)."""
        options.pick("scene", ("pick_and_place",))
        return evaluate_arm(self, x, scenes, seed, simulator=options.pick("simulator", SIMULATORS))

    def render(self, x: Any, seed: int, out_dir: Path, options: EvalOptions) -> list[Path]:
        """``episode.png``, ``commands.png`` and ``episode.gif`` of one episode."""
        from wormjax.tasks.arm.viz import animate_arm_episode, plot_arm_episode
        from wormjax.viz.controller import plot_command_neurons

        options.pick("scene", ("pick_and_place",))
        simulator = options.pick("simulator", SIMULATORS)
        metrics, traj = self.episode(x, jax.random.key(seed), simulator=simulator)
        verdict = "placed" if metrics["success"] else "not placed"
        title = (
            f"{simulator}, scene seed {seed}: {verdict}, {metrics['place_error_m']:.3f} m from B"
        )
        return [
            plot_arm_episode(traj, out_dir / "episode.png", title=title),
            plot_command_neurons(traj, self.controller, out_dir / "commands.png", title=title),
            animate_arm_episode(traj, out_dir / "episode.gif", every=options.every),
        ]

    def write_figures(self, x: Any, run_dir, title: str) -> None:
        """The command neurons' activation in the first training scene (whole controller)."""
        from wormjax.viz.controller import plot_command_neurons

        simulator = "mjx" if self.stage == "mjx" else "surrogate"
        _, rec = self.episode(x, self.scene_keys[0], simulator)
        plot_command_neurons(rec, self.controller, run_dir / "commands.png", title=title)


def evaluate_arm(
    task: MjxArmTask, x: Any, scenes: int, seed: int, simulator: str = "mjx"
) -> dict[str, float]:
    """The whole controller ``x`` (a stage vector of ``task``) in ``scenes`` scenes drawn from
    ``seed``: ``success_rate`` and ``command_order_ok_rate`` (the fraction of successful episodes
    whose command neurons activated in the designed order), mean place error."""
    params = task._params(jnp.asarray(np.asarray(x), task.base.w.dtype))
    keys = jax.random.split(jax.random.key(seed), scenes)
    sim = task.simulator(simulator)

    def one(k):
        final, rec = arm_closed_loop(task.controller, params, sim, k, task.ticks, True)
        return sim.metrics(final), rec["v_mv"]

    metrics, v = jax.jit(jax.vmap(one))(keys)
    success = np.asarray(metrics["success"])
    order = np.array([command_order_ok(task.controller, v[i]) for i in range(scenes)])
    ok = order[success]
    return {
        "scenes": int(scenes),
        "seed": int(seed),
        "simulator": simulator,
        "success_rate": float(success.mean()),
        "command_order_ok_rate": float(ok.mean()) if ok.size else 0.0,
        "mean_place_error_m": float(np.asarray(metrics["place_error_m"]).mean()),
    }
