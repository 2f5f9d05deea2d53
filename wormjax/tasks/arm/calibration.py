"""The arm's calibration stage (``task.kind = "mjx_arm_calibration"``, docs/mjx_arm.md): two
scalars of a trained controller, searched on a grid on MuJoCo's C engine.

The edge stage's vector, carried over to the design where ``grasp`` holds the joints
(``task.grasp_holds``), still lets go 2-3 cm before B: ``t_at_b`` ("arrived at B") fires while
B's servo neurons still report an error the arm then goes on to close. The stage searches

* ``W``: the weight of the 14 hold synapses (``grasp`` inhibiting every joint motor neuron,
  :func:`hold_synapses`), and
* ``K``: a gain on the ``w`` of the ten inhibitory synapses from B's servo neurons to ``t_at_b``
  (:func:`release_synapses`): above 1 the trigger waits for a smaller error,

over the grid ``hold_weights`` x ``release_gains``. Each point runs the whole controller, nothing
forced, in ``scenes`` scenes of the training stream of each of ``calibration_seeds`` on the C
engine; its cost is ``order_weight * (1 - in-order rate) + (1 - placed rate)``, the mean over the
seeds (the command order, the issue's binding goal, first). With ``weight_noise_std`` and
``noise_draws`` > 1 the rates are the mean over ``noise_draws`` copies of the point's synaptic
weights, the first as they are, the others with Gaussian noise of that standard deviation (fixed
draws from the experiment seed, the same for every point), so the grid prefers a point that keeps
working when its weights are perturbed. The best point's whole vector is the
stage's ``best.npy``; every point is a line of ``metrics.jsonl``.

Why a grid on the C engine and not an optimiser's jitted cost: the kinematic surrogate hardly
feels these weights (the ``hold`` stage moved them by less than its noise), MJX episodes of the
arm are slow on a CPU, and the C engine is the simulator the held-out figures are judged on. The
stage therefore has its own run (:attr:`wormjax.tasks.base.TaskSpec.run`); it resumes point by
point.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from wormjax.tasks.arm.config import ArmTaskConfig

__all__ = [
    "ArmCalibrationConfig",
    "hold_synapses",
    "release_synapses",
    "calibrated_params",
    "run_calibration",
]


@dataclass(frozen=True)
class ArmCalibrationConfig(ArmTaskConfig):
    """The ``[task]`` of ``kind = "mjx_arm_calibration"``: the arm task's keys (``init_params``
    names the vector to calibrate; ``scenes``: training scenes a seed; ``grasp_holds`` must be
    true) and the grid: ``hold_weights`` (W, the hold synapses' weight), ``release_gains`` (K, the
    gain on ``t_at_b``'s ten servo-error inhibitions), ``calibration_seeds`` (training streams),
    ``order_weight`` (the cost's weight on the out-of-order rate); ``weight_noise_std`` and
    ``noise_draws``: each point's rates averaged over perturbed copies of its weights (module
    docstring)."""

    kind: str = "mjx_arm_calibration"
    stage: str = "calibrate"
    scenes: int = 200
    grasp_holds: bool = True
    hold_weights: tuple[float, ...] = (1.0, 2.0, 4.0)
    release_gains: tuple[float, ...] = (1.0, 1.1, 1.2)
    calibration_seeds: tuple[int, ...] = (7, 8)
    order_weight: float = 10.0

    STAGES: ClassVar[tuple[str, ...]] = ("calibrate",)
    NOISY_STAGES: ClassVar[tuple[str, ...]] = ("calibrate",)

    def evaluated_task(self) -> ArmTaskConfig:
        """The ``mjx_arm`` config that tries this stage's vectors on scenes (``wormjax evaluate``
        and ``render`` of a calibration run): the same keys, the hold design, the ``mjx``
        stage's entries."""
        keep = {f.name for f in dataclasses.fields(ArmTaskConfig)}
        values = {k: v for k, v in dataclasses.asdict(self).items() if k in keep}
        return ArmTaskConfig(**{**values, "kind": "mjx_arm", "stage": "mjx"})

    def problems(self) -> list[tuple[str, str]]:
        out = super().problems()
        if not self.grasp_holds:
            out.append(("grasp_holds", "must be true: the stage calibrates the hold synapses"))
        for key in ("hold_weights", "release_gains"):
            values = getattr(self, key)
            if not values or any(not v >= 0.0 for v in values):
                out.append((key, f"must be a non-empty array of numbers >= 0, got {list(values)}"))
        if not self.calibration_seeds:
            out.append(("calibration_seeds", "must name at least one training seed"))
        if not self.order_weight >= 0.0:
            out.append(("order_weight", f"must be >= 0, got {self.order_weight}"))
        return out


def _chemical(controller, keep) -> np.ndarray:
    st = controller.structure
    names = st.names
    erev = np.asarray(controller.params.erev_mv)
    return np.array(
        [
            i
            for i, (a, b) in enumerate(zip(st.syn_pre, st.syn_post))
            if keep(names[a], names[b], float(erev[i]))
        ],
        dtype=int,
    )


def hold_synapses(controller) -> np.ndarray:
    """Indices (into ``params.w``) of the hold synapses: ``grasp`` onto every joint motor neuron
    (14 with ``grasp_holds``; none without), the entries of the hold stage's mask
    (:func:`wormjax.tasks.arm.stages.hold_mask`)."""
    from wormjax.tasks.arm.stages import hold_mask

    return np.flatnonzero(np.asarray(hold_mask(controller).w))


def release_synapses(controller) -> np.ndarray:
    """Indices (into ``params.w``) of the ten inhibitory synapses from B's servo neurons
    (``b_<joint><sign>``) to ``t_at_b``."""
    from wormjax.circuit.circuit import E_INHIBITORY_MV

    return _chemical(
        controller,
        lambda pre, post, erev: (
            post == "t_at_b" and pre.startswith("b_") and erev == float(E_INHIBITORY_MV)
        ),
    )


def calibrated_params(controller, params, hold_w: float, gain: float):
    """``params`` with the hold synapses' ``w`` at ``hold_w`` and ``t_at_b``'s servo-error
    inhibitions' ``w`` times ``gain``.

    Raises:
        ValueError: the controller has no hold synapses (the design without ``grasp_holds``).
    """
    hold, release = hold_synapses(controller), release_synapses(controller)
    if hold.size == 0:
        raise ValueError("the controller has no hold synapses: calibrate the grasp_holds design")
    w = params.w.at[hold].set(hold_w).at[release].multiply(gain)
    return dataclasses.replace(params, w=w)


def _rates(task, scenes, x) -> tuple[float, float]:
    """``(placed, in order)`` rates of ``task``'s stage vector ``x`` in ``scenes`` (C engine)."""
    from wormjax.tasks.arm.task import episode_outcomes

    metrics, order = episode_outcomes(task, x, scenes, "mujoco")
    return float(np.mean(metrics["success"])), float(np.mean(order))


def _done_rows(path: Path) -> dict[tuple[float, float], dict[str, Any]]:
    """The finished points of an earlier run, by ``(hold_w, release_gain)``; a line cut short
    by a crash is skipped (its point runs again)."""
    rows = {}
    if path.is_file():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[(row["hold_w"], row["release_gain"])] = row
    return rows


def run_calibration(config: Any, run_dir: Path, resume: bool = False) -> dict[str, Any]:
    """The calibration stage of ``config`` (an experiment config whose ``task`` is an
    :class:`ArmCalibrationConfig`) in ``run_dir``: every grid point's rates (``metrics.jsonl``,
    one line a point, kept on ``resume``), the best point's whole vector (``best.npy``) and the
    summary (``summary.json``: ``best_cost``, ``hold_w``, ``release_gain``, the rates,
    ``total_s`` over this run and the runs it resumes)."""
    from wormjax.tasks.arm.scenes import draw_scenes, scene_key
    from wormjax.tasks.arm.task import MjxArmTask
    from wormjax.tasks.base import load_params_vector

    t: ArmCalibrationConfig = config.task
    started = time.perf_counter()
    base = load_params_vector(t.init_params) if t.init == "params" else None
    try:
        task = MjxArmTask.build(
            "kinematic", scenes=1, base=base, workspace_m=t.workspace_m, grasp_holds=True
        )
    except ValueError as exc:
        raise ValueError(f"task.init_params {t.init_params}: {exc}") from None
    seeds = tuple(int(s) for s in t.calibration_seeds)
    # the weights' perturbations (the stage vector of the kinematic task is every synaptic weight)
    rng = np.random.default_rng(config.experiment.seed)
    dim = int(task.initial_vector().size)
    noise = [np.zeros(dim, np.float32)] + [
        (t.weight_noise_std * rng.standard_normal(dim)).astype(np.float32)
        for _ in range(max(t.noise_draws, 1) - 1)
    ]
    scenes = {s: draw_scenes(scene_key(s, "train"), t.scenes, task.env.ranges) for s in seeds}
    metrics_path = run_dir / "metrics.jsonl"
    done = _done_rows(metrics_path) if resume else {}
    # the finished points only (none for a fresh run; a line a crash cut short is dropped)
    metrics_path.write_text("".join(json.dumps(r) + "\n" for r in done.values()))
    # seconds spent by earlier runs of this stage (a resumed run adds to them)
    offset = max((row["elapsed_s"] for row in done.values()), default=0.0)
    points = list(itertools.product(map(float, t.hold_weights), map(float, t.release_gains)))
    rows = []
    with open(metrics_path, "a", encoding="utf-8") as out:
        for k, (hold_w, gain) in enumerate(points):
            if (hold_w, gain) in done:
                rows.append(done[(hold_w, gain)])
                continue
            params = calibrated_params(task.controller, task.base, hold_w, gain)
            point = dataclasses.replace(task, base=params)
            x = np.asarray(point.initial_vector())
            per = {
                s: np.mean([_rates(point, scenes[s], x + n) for n in noise], axis=0).tolist()
                for s in seeds
            }
            placed = float(np.mean([p for p, _ in per.values()]))
            order = float(np.mean([o for _, o in per.values()]))
            row = {
                "phase": "calibrate",
                "point": k,
                "hold_w": hold_w,
                "release_gain": gain,
                "placed": placed,
                "in_order": order,
                "per_seed": {str(s): {"placed": p, "in_order": o} for s, (p, o) in per.items()},
                "weight_copies": len(noise),
                "weight_noise_std": t.weight_noise_std if len(noise) > 1 else 0.0,
                "cost": t.order_weight * (1.0 - order) + (1.0 - placed),
                "elapsed_s": offset + time.perf_counter() - started,
            }
            out.write(json.dumps(row) + "\n")
            out.flush()
            rows.append(row)
            if config.output.progress:
                print(
                    f"calibrate {k + 1}/{len(points)}: W {hold_w:g}, K {gain:g}: placed "
                    f"{placed:.3f}, in order {order:.3f}, cost {row['cost']:.4f}",
                    file=sys.stderr,
                    flush=True,
                )
    best = min(rows, key=lambda r: r["cost"])  # the first of equal costs, in grid order
    params = calibrated_params(task.controller, task.base, best["hold_w"], best["release_gain"])
    chosen = dataclasses.replace(task, base=params)
    vector = chosen.full_vector(chosen.initial_vector())
    np.save(run_dir / "best.npy", np.asarray(vector))
    summary = {
        "task": t.kind,
        "best_cost": best["cost"],
        "hold_w": best["hold_w"],
        "release_gain": best["release_gain"],
        "placed": best["placed"],
        "in_order": best["in_order"],
        "points": len(points),
        "scenes_per_seed": t.scenes,
        "calibration_seeds": list(seeds),
        "total_s": offset + time.perf_counter() - started,
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def report(summary: dict[str, Any]) -> list[str]:
    """The chosen point, one line."""
    return [
        f"calibrated: hold synapses' w {summary['hold_w']:g}, t_at_b gain "
        f"{summary['release_gain']:g}: placed {summary['placed']:.3f}, in order "
        f"{summary['in_order']:.3f} on {summary['scenes_per_seed']} training scenes x "
        f"{len(summary['calibration_seeds'])} seeds (C engine)"
    ]
