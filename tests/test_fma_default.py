"""The default arithmetic (XLA free to use fused multiply-add) against the authors' simulator.

conftest.py turns FMA off so that the rest of the suite can compare with the authors' float32
arithmetic at print precision. Users who do not set that flag get FMA; this test runs that
configuration in a fresh process and checks the issue's tolerances still hold.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = r"""
import json, sys
import numpy as np
from wormjax.circuit import compile_circuit
from wormjax.data import authors_file, robot_trace_path
from wormjax.dynamics import reset_potentials, simulate
from wormjax.io import read_bnn
from wormjax.tasks.legacy_parking import bind_park, park_rollout, park_schedule, read_trace
oracle = sys.argv[1]
out = {}
for net in ("opt_1", "npark", "noopt"):
    st, p = compile_circuit(read_bnn(authors_file(net + ".bnn")))
    ref = np.loadtxt(f"{oracle}/openloop_{net}.csv", delimiter=",", skiprows=1)[:, 1:]
    v = np.asarray(simulate(st, p, reset_potentials(st, p), None, 0.01, n_steps=2000))
    out["open_" + net] = float(np.abs(v - ref).max())
st, p = compile_circuit(bind_park(read_bnn(authors_file("opt_1.bnn"))))
ref = np.loadtxt(f"{oracle}/ramp_opt_1_all.csv", delimiter=",", skiprows=1)
u = ref[1:, [2, 3, 4, 1]].astype(np.float32)
v = np.asarray(simulate(st, p, reset_potentials(st, p), u, 0.01))
out["ramp"] = float(np.abs(v - ref[:, 5:]).max())
trace = read_trace(robot_trace_path())
for net in ("opt_1", "npark"):
    st, p = compile_circuit(bind_park(read_bnn(authors_file(net + ".bnn"))))
    cost, traj = park_rollout(st, p, park_schedule(trace, n_steps=3000), record=True)
    ref = np.loadtxt(f"{oracle}/closed_{net}_eval.csv", delimiter=",", skiprows=1)
    out["xy_" + net] = float(max(np.abs(np.asarray(traj["x"]) - ref[1:, 2]).max(),
                                 np.abs(np.asarray(traj["y"]) - ref[1:, 3]).max()))
    out["cost_" + net] = float(park_rollout(st, p, park_schedule(trace))[0])
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def default_fp():
    env = dict(os.environ)
    flags = " ".join(f for f in env.get("XLA_FLAGS", "").split() if "xla_cpu_max_isa" not in f)
    env["XLA_FLAGS"] = flags
    oracle = Path(__file__).parent / "data" / "oracle"
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(oracle)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_default_arithmetic_open_loop(default_fp):
    for net in ("opt_1", "npark", "noopt"):
        assert default_fp["open_" + net] < 1e-3
    # Near the ramp's switching event (step ~70) the network sits on a saddle that amplifies
    # float32 rounding ~300-fold; with FMA the ramp agrees to a few 1e-3 mV (1.8e-3 seen), without
    # FMA to 8e-6 mV (test_oracle.py).
    assert default_fp["ramp"] < 1e-2


def test_default_arithmetic_closed_loop(default_fp):
    assert default_fp["xy_opt_1"] < 1e-3 and default_fp["xy_npark"] < 1e-3
    assert default_fp["cost_opt_1"] == pytest.approx(0.0844822377, rel=5e-3)
    assert default_fp["cost_npark"] == pytest.approx(0.087085478, rel=5e-3)
