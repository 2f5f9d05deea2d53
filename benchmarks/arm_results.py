"""The arm controller's held-out figures (issue 19): the untrained design and each trained stage of a
schedule run, on fresh test scenes of one seed, on the simulators asked for. Appends one JSON line
(with device, versions and the command) per vector and simulator to ``--out`` and writes the
untrained design's lines to ``--untrained`` as well.

    python benchmarks/arm_results.py --run runs/arm --seed 20261220 --scenes mujoco=50 surrogate=200

Stage vectors are read from ``RUN/<k>-<stage>/best.npy`` (every stage the run has), each on the
design its ``config.toml`` names (``task.grasp_holds``); the untrained vector is the design's
(:meth:`wormjax.tasks.arm.task.MjxArmTask.initial_vector`; ``--grasp-holds``: the design with the
hold synapses).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from records import append_record

from wormjax.circuit.compiled import ravel_trainable
from wormjax.io.toml_file import read_toml
from wormjax.tasks.arm.task import SIMULATORS, MjxArmTask, evaluate_arm, weight_mask
from wormjax.tasks.evaluation import run_record

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "mjx_arm"


def _counts(items: list[str]) -> list[tuple[str, int]]:
    out = []
    for item in items:
        name, _, n = item.partition("=")
        if name not in SIMULATORS or not n.isdigit() or int(n) < 1:
            raise SystemExit(f"--scenes {item!r}: want SIMULATOR=N, SIMULATOR one of {SIMULATORS}")
        out.append((name, int(n)))
    return out


def _grasp_holds(stage: Path) -> bool:
    """Whether a stage folder's ``config.toml`` trained the design with ``task.grasp_holds``."""
    config = stage / "config.toml"
    if not config.is_file():
        return False
    return bool(read_toml(config, SystemExit, "config").get("task", {}).get("grasp_holds", False))


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", required=True, help="a schedule's run folder")
    p.add_argument("--seed", type=int, required=True, help="the test seed (never used for tuning)")
    p.add_argument("--scenes", nargs="+", default=["mujoco=50", "surrogate=200"])
    p.add_argument("--workspace-m", type=float, default=None)
    p.add_argument(
        "--stages", nargs="+", default=None, help="only these vectors (e.g. 2-kinematic)"
    )
    p.add_argument(
        "--noise-std",
        type=float,
        default=0.0,
        help="Gaussian noise, added to the entries --noise-on names",
    )
    p.add_argument(
        "--noise-on",
        choices=("weights", "all"),
        default="weights",
        help="the synaptic weights w only, or every trained entry (w, mu mV, sigma /mV)",
    )
    p.add_argument("--noise-draws", type=int, default=1, help="perturbed copies of each vector")
    p.add_argument(
        "--grasp-holds",
        action="store_true",
        help="the untrained design with grasp holding the joints (task.grasp_holds)",
    )
    p.add_argument("--out", default=str(OUT / "results.jsonl"))
    p.add_argument("--untrained", default=str(OUT / "untrained.json"))
    args = p.parse_args(argv)
    counts = _counts(args.scenes)
    if args.noise_std < 0 or args.noise_draws < 1:
        raise SystemExit("--noise-std must be >= 0 and --noise-draws >= 1")
    task = MjxArmTask.build("motor", scenes=1, grasp_holds=args.grasp_holds)
    vectors = [("untrained", task.full_vector(task.initial_vector()), args.grasp_holds)]
    for stage in sorted(Path(args.run).glob("[0-9]-*")):
        if (stage / "best.npy").is_file():
            vectors.append((stage.name, np.load(stage / "best.npy"), _grasp_holds(stage)))
    command = "python benchmarks/arm_results.py " + " ".join(argv or sys.argv[1:])
    if args.stages:
        vectors = [v for v in vectors if v[0] in args.stages]
    rows = []
    untrained = []
    for name, full, holds in vectors:
        ctl = MjxArmTask.build("motor", scenes=1, grasp_holds=holds).controller
        # 1 where an entry of a whole vector is a synaptic weight w, else 0
        is_weight = np.asarray(ravel_trainable(weight_mask(ctl), ctl.mask), np.float32)
        for simulator, n in counts:
            t0 = time.perf_counter()
            draws = []
            for d in range(args.noise_draws if args.noise_std > 0 else 1):
                noise = np.random.default_rng(d).normal(0.0, args.noise_std, full.shape)
                if args.noise_on == "weights":  # the w entries of the whole vector only
                    noise = noise * is_weight
                base = (full + noise).astype(full.dtype)
                t = MjxArmTask.build("motor", scenes=1, base=base, grasp_holds=holds)
                x = t.initial_vector()
                draws.append(evaluate_arm(t, x, n, args.seed, simulator, args.workspace_m))
            r = {k: (float(np.mean([d[k] for d in draws])) if k.endswith(("rate", "_m")) and
                     not k.startswith("workspace") else v) for k, v in draws[0].items()}  # fmt: skip
            row = {
                "benchmark": "arm_results",
                "vector": name,
                "grasp_holds": holds,
                **r,
                "noise_std": args.noise_std,
                "noise_on": args.noise_on,
                "noise_draws": len(draws),
                "success_rate_per_draw": [d["success_rate"] for d in draws],
                "wall_s": round(time.perf_counter() - t0, 1),
                "command": command,
                **run_record(),
            }
            print(append_record(args.out, row), flush=True)
            rows.append(row)
            if name == "untrained":
                untrained.append(row)
    if untrained and args.noise_std == 0:
        Path(args.untrained).write_text("".join(json.dumps(r) + "\n" for r in untrained))
    return rows


if __name__ == "__main__":
    main()
