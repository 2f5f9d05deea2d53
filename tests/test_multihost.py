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


def _spawn(process: int, n_processes: int, port: int, devices: int):
    env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={devices}")
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(process), str(n_processes), str(port)],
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
