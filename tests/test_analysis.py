import json
import os
import subprocess
import sys
import tempfile

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import PARKING_DESIGN

from wormjax.analysis.fixed_points import (
    NeuronConstants,
    bifurcation_sweep,
    conservation_fixed_points,
    self_conservation_bifurcations,
    self_conservation_fixed_points,
)
from wormjax.analysis.operators import analyze_operators, cross_correlation
from wormjax.analysis.pathways import sensory_motor_pathways
from wormjax.circuit import Circuit, Role, compile_circuit
from wormjax.design import self_conservation
from wormjax.dynamics import simulate


@pytest.fixture(scope="module")
def ops():
    return analyze_operators(jax.random.key(1), n_steps=4000, n_trials=16)


def test_cross_correlation_of_a_shifted_signal():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4, 2000))
    y = np.roll(x, 5, axis=1)  # y(t) = x(t - 5): y later
    lags, c = cross_correlation(x, y, 20)
    assert lags[np.argmax(c)] == 5 and c.max() > 0.95
    lags, c = cross_correlation(x, -x, 3)
    assert c[3] == pytest.approx(-1.0)


def test_excitation_coupling_positive_at_zero_lag(ops):
    for name in ("excitation", "coupling"):
        lag, peak = ops[name].peak(+1, (-3, 3))
        assert peak > 0.3 and abs(lag) <= 0.1, (name, lag, peak)


def test_inhibition_selection_negative_at_zero_lag(ops):
    for name in ("inhibition", "selection"):
        lag, peak = ops[name].peak(-1, (-3, 3))
        assert peak < -0.1 and abs(lag) <= 0.1, (name, lag, peak)
        assert ops[name].peak(+1, (-0.5, 0.5))[1] < 0.1  # no positive lobe near zero lag


def test_sequencing_positive_after_and_negative_before(ops):
    r = ops["sequencing"]
    lag_pos, pos = r.peak(+1, (0.0, 3.0))
    lag_neg, neg = r.peak(-1, (-3.0, 0.0))
    assert pos > 0.05 and 0 < lag_pos <= 0.2
    assert neg < -0.05 and -0.2 <= lag_neg < 0


def _memory(r):
    """Mean correlation 0.3-1.5 s away from zero lag, both sides."""
    lags = np.r_[-np.arange(0.3, 1.5, 0.1), np.arange(0.3, 1.5, 0.1)]
    return float(np.mean([r.at(lag) for lag in lags]))


def _half_width(r):
    sel = r.lags_s >= 0
    return float(r.lags_s[sel][np.argmax(r.xcorr[sel] < 0.5 * r.at(0))])


def test_conservation_has_memory_that_weak_weights_lose(ops):
    strong, weak = ops["conservation"], ops["conservation_weak"]
    assert strong.at(0) > 0.8 and weak.at(0) < strong.at(0)
    assert _memory(strong) > 0.12 and _memory(weak) < 0.08
    assert _memory(strong) > 3 * abs(_memory(weak))
    assert _half_width(strong) > 1.8 * _half_width(weak)
    assert _half_width(strong) > 1.8 * _half_width(ops["excitation"])


def test_self_conservation_fixed_points_both_sides_of_the_bifurcation():
    bif = self_conservation_bifurcations()
    w_star = bif["w_lower"]
    weak = self_conservation_fixed_points(0.99 * w_star)
    assert len(weak) == 1 and weak[0].stable and abs(weak[0].v_mv[0] + 70) < 1
    strong = self_conservation_fixed_points(2.0)
    assert [fp.stable for fp in strong] == [True, False, True]
    rest, middle, active = (fp.v_mv[0] for fp in strong)
    assert abs(rest + 70) < 1 and -50 < middle < -35 and -30 < active < -15
    assert len(self_conservation_fixed_points(1.01 * w_star)) == 3


def test_bifurcation_weight_is_a_saddle_node():
    k = NeuronConstants()
    bif = self_conservation_bifurcations(k)
    w, v = bif["w_lower"], bif["v_lower_mv"]

    def f(x):
        g = 1 / (1 + np.exp(-k.sigma_per_mv * (x - k.mu_mv)))
        return k.gleak * (k.vleak_mv - x) + w * g * (k.erev_mv - x)

    h = 1e-4
    assert abs(f(v)) < 1e-6  # on the nullcline ...
    assert abs((f(v + h) - f(v - h)) / (2 * h)) < 1e-5  # ... with a double root
    assert 1.0 < w < 1.2


def test_stable_fixed_points_attract_the_simulated_neuron():
    c = Circuit(name="s").add_neuron("X", Role.INTER)
    c = self_conservation(c, "X", 2.0)
    st, p = compile_circuit(c)
    fps = self_conservation_fixed_points(2.0)
    for v0, target in ((-60.0, fps[0]), (-30.0, fps[2])):
        v = simulate(st, p, jnp.array([v0]), None, 0.01, n_steps=3000)
        assert float(v[-1, 0]) == pytest.approx(target.v_mv[0], abs=0.01)


def test_conservation_nullclines_intersections():
    strong = conservation_fixed_points(2.0)
    assert [fp.stable for fp in strong] == [True, False, True]
    assert all(abs(fp.v_mv[0] - fp.v_mv[1]) < 1e-6 for fp in strong)  # symmetric pair
    weak = conservation_fixed_points(0.3)
    assert len(weak) == 1 and weak[0].stable


def test_bifurcation_sweep_json_shape():
    d = bifurcation_sweep(np.linspace(0.25, 5.0, 12))
    assert set(d["constants"]) == {"cm", "gleak", "vleak_mv", "erev_mv", "mu_mv", "sigma_per_mv"}
    assert len(d["self_conservation"]) == 12
    assert all(
        set(fp) == {"v_mV", "stable"}
        for row in d["self_conservation"]
        for fp in row["fixed_points"]
    )
    json.dumps(d)


def test_cli_bifurcation_json_prints_only_json():
    r = subprocess.run(
        [sys.executable, "-m", "wormjax", "analyze", "bifurcation", "--json"],
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),
        env=dict(os.environ),
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert len(d["self_conservation"]) >= 10
    assert d["bifurcation_weight"] == pytest.approx(
        self_conservation_bifurcations()["w_lower"], rel=1e-3
    )
    assert d["constants"]["cm"] == 0.05 and d["constants"]["sigma_per_mv"] == 0.5


def test_pathways_of_the_parking_design():
    from wormjax.design import build_circuit, load_task

    c = build_circuit(load_task(PARKING_DESIGN))
    paths = sensory_motor_pathways(c)
    assert len(paths) == 18
    assert {str(p) for p in paths} >= {
        "x ~ t_level -> reverse_right -> turn_right",
        "y ~ t_parked -> stop -| backward",
    }
    assert all(p.neurons[0] in ("x", "y", "theta") for p in paths)
    assert len(sensory_motor_pathways(c, lateral=True)) > len(paths)
