"""The MJX rover's memetic training round over 1, 2, 4, 8 GPUs of one machine (issue 22): weak
scaling, equality of a fixed population, and one process a GPU under ``jax.distributed``.

Each device count N runs ``wormjax run experiments/mjx_parking.toml`` in a subprocess that sees
only N devices (``CUDA_VISIBLE_DEVICES=0..N-1``; ``--platform cpu``: N forced host devices, a
smoke run), with ``--pop-per-device`` particles a device (``memetic.pop_size`` = N x that,
``experiment.devices`` = N), ``--rounds`` rounds and the horizon cut to ``--ticks`` so that every
count fits one 10-minute call. From each run's ``metrics.jsonl`` it takes the rounds after the
first (``elapsed_s`` differences; compile is apart, in ``summary.json``) and reports rounds/s and
the weak-scaling efficiency: rounds/s at N over rounds/s at 1 (each device's work is the same at
every N). ``--fixed-pop`` runs that population on 1 device and on the largest N and compares
their best costs and vectors (the same search bit for bit where the arithmetic allows).
``--distributed`` reruns the largest N as N processes of one GPU each (``WORMJAX_DISTRIBUTED=1``,
a coordinator on localhost) against the one-process figure (on the 2-core CPU the processes'
MJX compiles outlast gloo's 30 s key-value timeout, so that part is for GPUs). NCCL's NVLink multicast stays off
(``NCCL_NVLS_ENABLE=0``, KINDS.md). One JSON line a measurement goes to ``--out``.

    python benchmarks/multi_gpu_scaling.py --counts 1 2 4 8 --rounds 3 --ticks 500 \\
        --fixed-pop 8192 --distributed --out benchmarks/results.jsonl
    python benchmarks/multi_gpu_scaling.py --platform cpu --counts 1 2 --pop-per-device 4 \\
        --scenes 1 --ticks 20 --rounds 3 --fixed-pop 8 --distributed   # a CPU smoke run
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from records import ROOT, append_record, positive_int, provenance

CONFIG = ROOT / "experiments" / "mjx_parking.toml"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _env(platform: str, visible: list[int]) -> dict[str, str]:
    """The environment of a process that sees the devices ``visible`` (GPU indices; on a CPU
    that many forced host devices)."""
    env = dict(os.environ, NCCL_NVLS_ENABLE="0")
    if platform == "gpu":
        env["CUDA_VISIBLE_DEVICES"] = ",".join(map(str, visible))
    else:
        env["JAX_PLATFORMS"] = "cpu"
        flags = env.get("XLA_FLAGS", "")
        env["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={len(visible)}".strip()
    return env


def _sets(args, pop: int, devices: int) -> list[str]:
    items = {
        "memetic.pop_size": pop,
        "experiment.devices": devices,
        "memetic.max_rounds": args.rounds,
        "memetic.patience": args.rounds + 1,
        "experiment.max_seconds": 0,
        "experiment.target_cost": -1,
        "task.scenes": args.scenes,
        "task.avoidance_scenes": args.avoidance_scenes,
        "task.ticks": args.ticks,
        "checkpoint.every_rounds": args.rounds,
        "output.plots": "false",
        "output.progress": "false",
    }
    return [x for k, v in items.items() for x in ("--set", f"{k}={v}")]


def _timings(run: Path) -> dict:
    rows = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
    summary = json.loads((run / "summary.json").read_text())
    t = np.array([r["elapsed_s"] for r in rows])
    steps = np.diff(t)  # the rounds after the first
    return {
        "rounds": len(rows),
        "round_s": [float(x) for x in steps],
        "rounds_per_s": float(len(steps) / steps.sum()) if steps.size else None,
        "compile_s": summary.get("compile_s"),
        "best_cost": summary.get("best_cost"),
        "best_costs": [r["best_cost"] for r in rows],
    }


def _one_process(args, work: Path, name: str, devices: int, pop: int) -> dict:
    run = work / name
    command = [sys.executable, "-u", "-m", "wormjax", "run", str(CONFIG), "--out", str(run)]
    env = _env(args.platform, list(range(devices)))
    t0 = time.perf_counter()
    done = subprocess.run(
        [*command, *_sets(args, pop, devices)], env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(f"{name}: wormjax run failed:\n{done.stderr[-3000:]}")
    return {"wall_s": time.perf_counter() - t0, **_timings(run), "best": np.load(run / "best.npy")}


def _processes(args, work: Path, name: str, n: int, pop: int) -> dict:
    """``n`` processes of one device each under ``jax.distributed`` (``experiment.devices`` = 0:
    every device of every process); process 0 writes the run folder."""
    run, port = work / name, _free_port()
    command = [sys.executable, "-u", "-m", "wormjax", "run", str(CONFIG), "--out", str(run)]
    procs = []
    t0 = time.perf_counter()
    for i in range(n):
        env = _env(args.platform, [i] if args.platform == "gpu" else [0])
        env.update(
            WORMJAX_DISTRIBUTED="1",
            JAX_COORDINATOR_ADDRESS=f"localhost:{port}",
            JAX_NUM_PROCESSES=str(n),
            JAX_PROCESS_ID=str(i),
        )
        procs.append(
            subprocess.Popen(
                [*command, *_sets(args, pop, 0)],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
            )
        )
    for i, p in enumerate(procs):
        err = p.communicate()[1]
        if p.returncode != 0:
            raise SystemExit(f"{name}: process {i} failed:\n{err[-3000:]}")
    return {"wall_s": time.perf_counter() - t0, **_timings(run), "best": np.load(run / "best.npy")}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--platform", choices=("gpu", "cpu"), default="gpu")
    p.add_argument("--counts", type=positive_int, nargs="+", default=[1, 2, 4, 8])
    p.add_argument("--pop-per-device", type=positive_int, default=4096)
    p.add_argument("--rounds", type=positive_int, default=3, help="at least 2 (one is timed apart)")
    p.add_argument("--scenes", type=positive_int, default=16)
    p.add_argument("--avoidance-scenes", type=int, default=0)
    p.add_argument("--ticks", type=positive_int, default=500, help="control ticks an episode")
    p.add_argument("--fixed-pop", type=int, default=0, help="also this population on 1 and max N")
    p.add_argument("--distributed", action="store_true", help="also one process a device")
    p.add_argument("--out", help="append one JSON line a measurement")
    args = p.parse_args(argv)
    if args.rounds < 2:
        p.error("--rounds must be >= 2: the first round is not timed")
    base = {
        "benchmark": "multi_gpu_scaling",
        "platform": args.platform,
        "pop_per_device": args.pop_per_device,
        "scenes": args.scenes,
        "avoidance_scenes": args.avoidance_scenes,
        "ticks": args.ticks,
        "rounds": args.rounds,
        **provenance(("jax", "jaxlib", "mujoco", "mujoco-mjx")),
    }
    rows = []

    def emit(row):  # printed and appended as measured, so a call cut short keeps what it had
        rows.append(row)
        print(json.dumps(row), flush=True)
        if args.out:
            append_record(args.out, row)

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        one = None
        for n in args.counts:
            r = _one_process(args, work, f"n{n}", n, n * args.pop_per_device)
            one = r if n == 1 else one
            eff = r["rounds_per_s"] / one["rounds_per_s"] if one and r["rounds_per_s"] else None
            emit({**base, "kind": "weak", "devices": n, "processes": 1,
                         "pop_size": n * args.pop_per_device,
                         **{k: v for k, v in r.items() if k != "best"},
                         "weak_scaling_efficiency": eff})  # fmt: skip
            print(f"{n} device(s): {r['rounds_per_s']:.3f} rounds/s"
                  + (f", efficiency {eff:.3f}" if eff is not None else ""), flush=True)  # fmt: skip
        top = max(args.counts)
        if args.fixed_pop and top > 1:
            a = _one_process(args, work, "fixed1", 1, args.fixed_pop)
            b = _one_process(args, work, f"fixed{top}", top, args.fixed_pop)
            equal = (
                bool(np.array_equal(a["best"], b["best"])) and a["best_costs"] == b["best_costs"]
            )
            diff = float(np.max(np.abs(a["best"] - b["best"])))
            emit({**base, "kind": "fixed_population", "pop_size": args.fixed_pop,
                         "devices": [1, top], "bitwise_equal": equal, "max_abs_best_diff": diff,
                         "best_costs": [a["best_costs"], b["best_costs"]]})  # fmt: skip
            print(f"fixed population {args.fixed_pop} on 1 and {top} devices: equal {equal}, "
                  f"largest difference in the best vector {diff:.3g}")  # fmt: skip
        if args.distributed and top > 1:
            try:
                r = _processes(args, work, f"d{top}", top, top * args.pop_per_device)
            except SystemExit as failed:
                emit({**base, "kind": "distributed", "devices": top, "error": str(failed)[-600:]})
                return
            same = next(x for x in rows if x["kind"] == "weak" and x["devices"] == top)
            ratio = r["rounds_per_s"] / same["rounds_per_s"]
            emit({**base, "kind": "distributed", "devices": top, "processes": top,
                         "pop_size": top * args.pop_per_device,
                         **{k: v for k, v in r.items() if k != "best"},
                         "against_one_process": ratio})  # fmt: skip
            print(f"{top} processes: {r['rounds_per_s']:.3f} rounds/s, {ratio:.3f} of one process")


if __name__ == "__main__":
    main()
