"""A memetic population over two hosts (two CPU processes under jax.distributed, two devices each)
gives the one-device result."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    process, n_processes, port = (int(a) for a in sys.argv[1:4])
    import jax
    if n_processes > 1:
        jax.config.update("jax_cpu_collectives_implementation", "gloo")
        jax.distributed.initialize(f"localhost:{port}", num_processes=n_processes,
                                   process_id=process)
    from wormjax.experiments.config import config_from_dict
    from wormjax.experiments.runner import _initial_state, build_task, compile_memetic_round

    devices = 0 if n_processes > 1 else 1  # 0: every device of every process
    c = config_from_dict({"experiment": {"seed": 3, "devices": devices},
                          "memetic": {"pop_size": 16, "local_steps": 2}})
    task = build_task(c)
    state, round_fn = compile_memetic_round(task, _initial_state(task, c), c)
    costs = []
    for _ in range(3):
        state = round_fn(state)
        costs.append(float(state.best_cost.addressable_data(0)))  # replicated on every host
    local = [s.data.shape for s in state.population.addressable_shards]
    print(json.dumps({"costs": costs, "best": np.asarray(state.best.addressable_data(0)).tolist(),
                      "devices": jax.device_count(), "local_shards": local}))
    """
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


def _spawn(process: int, n_processes: int, port: int, devices: int, cli: list[str] | None = None):
    """Process ``process`` of ``n_processes``: the script above, or with ``cli`` the ``wormjax``
    command under ``WORMJAX_DISTRIBUTED=1``."""
    # keep the flags conftest sets (the authors' arithmetic, no FMA): the one-device run in this
    # process uses them too
    flags = os.environ.get("XLA_FLAGS", "") + f" --xla_force_host_platform_device_count={devices}"
    env = dict(os.environ, XLA_FLAGS=flags.strip())
    if cli is None:
        command = ["-c", SCRIPT, str(process), str(n_processes), str(port)]
    else:
        command = ["-m", "wormjax", *cli]
        env.update(
            WORMJAX_DISTRIBUTED="1",
            JAX_COORDINATOR_ADDRESS=f"localhost:{port}",
            JAX_NUM_PROCESSES=str(n_processes),
            JAX_PROCESS_ID=str(process),
        )
    return subprocess.Popen(
        [sys.executable, *command],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _result(proc) -> dict:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.slow  # three processes, 15 s on 2 cores; the default run keeps the 4-device test
def test_two_hosts_give_the_one_device_result():
    port = _free_port()
    hosts = [_spawn(i, 2, port, devices=2) for i in range(2)]
    single = _result(_spawn(0, 1, port, devices=1))
    a, b = (_result(p) for p in hosts)
    assert a["devices"] == b["devices"] == 4  # the mesh spans both processes
    assert a["local_shards"] == b["local_shards"] == [[4, 50], [4, 50]]  # 16 particles, 4 a device
    assert a["costs"] == b["costs"] == single["costs"]  # every round's best cost, bit for bit
    assert a["best"] == b["best"] == single["best"]


def _finished(proc) -> str:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    return out


@pytest.mark.slow  # four processes and a single-device run, about 40 s on 2 cores
def test_wormjax_run_over_two_hosts_writes_the_one_device_run(tmp_path):
    """`WORMJAX_DISTRIBUTED=1 wormjax run ... --out DIR` on two CPU processes (two devices each):
    process 0 alone writes the run folder, whose metrics and best vector equal a one-device run's;
    `--resume` on both processes restores process 0's checkpoint and ends with the same result."""
    from wormjax.cli import main

    config = tmp_path / "c.toml"
    config.write_text(
        "[experiment]\nseed = 3\ndevices = 0\n[task]\nnetwork = 'opt_1'\n"
        "[memetic]\npop_size = 16\nmax_rounds = 3\nlocal_steps = 2\n"
        "[checkpoint]\nevery_rounds = 1\n[output]\nplots = false\nprogress = false\n"
    )
    hosts_dir, single_dir = tmp_path / "hosts", tmp_path / "single"
    args = ["run", str(config), "--out", str(hosts_dir)]
    port = _free_port()
    outs = [_finished(p) for p in [_spawn(i, 2, port, 2, args) for i in range(2)]]
    assert "wrote" in outs[0] and "process 1 of 2" in outs[1]
    assert (
        main(["run", str(config), "--set", "experiment.devices=1", "--out", str(single_dir)]) == 0
    )

    def read(run):
        rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
        return [r["best_cost"] for r in rows], (run / "best.npy").read_bytes()

    assert read(hosts_dir) == read(single_dir)  # every round's best cost and the best vector
    env = json.loads((hosts_dir / "environment.json").read_text())
    assert env["process_count"] == 2 and env["device_count"] == 4
    steps = {p.name for p in (hosts_dir / "checkpoints").iterdir() if p.name.isdigit()}
    assert steps == {"1", "2", "3"}  # process 0 saved the gathered state every round
    summary = json.loads((hosts_dir / "summary.json").read_text())
    port = _free_port()
    resumed = [_spawn(i, 2, port, 2, ["run", "--resume", str(hosts_dir)]) for i in range(2)]
    for p in resumed:
        _finished(p)
    again = json.loads((hosts_dir / "summary.json").read_text())
    assert again["best_cost"] == summary["best_cost"] and again["rounds"] == summary["rounds"]
