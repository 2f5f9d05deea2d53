"""Fixed points and bifurcation of the memory operators (paper Sec. IV, Fig. 2K-M).

Self-conservation: one neuron exciting itself, with leak G_L (E_L - V) and self-synapse
w g(V) (E - V), g(V) = 1 / (1 + exp(-sigma (V - mu))). Its fixed points solve

    f(V) = G_L (E_L - V) + w g(V) (E - V) = 0,   i.e.   w = W(V) = G_L (V - E_L) / (g(V) (E - V))

for V between E_L and E. W rises from 0 at E_L to a local maximum just above rest, falls to a local
minimum, and grows without bound toward E. A weight below the local minimum w* has one fixed point
(stable, near rest); between the minimum and the maximum there are three (stable near rest, unstable in
the middle, stable near the active level); the saddle-node at w* is the bifurcation. A fixed point is
stable when f'(V) < 0 (the Jacobian of the one-neuron system, computed with ``jax.jacfwd`` of the
library's vector field). C_m scales time only and does not move fixed points.

Two-neuron conservation (mutual excitation, weight w both ways): the nullclines are
``x = F(y)`` (dx/dt = 0) and ``y = F(x)`` with F(u) = (G_L E_L + w g(u) E) / (G_L + w g(u)); their
intersections are the fixed points, classified by the eigenvalues of the 2x2 Jacobian.

Root finding runs in float64 on the host (bisection to 1e-9 mV on sign changes of a fine grid).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import jax
import jax.numpy as jnp
import numpy as np

from wormjax.circuit.circuit import (
    DEFAULT_CM,
    DEFAULT_GLEAK,
    DEFAULT_MU_MV,
    DEFAULT_SIGMA_PER_MV,
    DEFAULT_VLEAK_MV,
    E_EXCITATORY_MV,
    Circuit,
    Role,
)
from wormjax.circuit.compiled import compile_circuit
from wormjax.design.operators import conservation, self_conservation
from wormjax.dynamics.ltc import vector_field

__all__ = [
    "NeuronConstants",
    "FixedPoint",
    "self_conservation_fixed_points",
    "self_conservation_bifurcations",
    "conservation_nullclines",
    "conservation_fixed_points",
    "bifurcation_sweep",
]


@dataclass(frozen=True)
class NeuronConstants:
    """The constants of the analysis; defaults are the authors' (reference README)."""

    cm: float = DEFAULT_CM
    gleak: float = DEFAULT_GLEAK
    vleak_mv: float = DEFAULT_VLEAK_MV
    erev_mv: float = E_EXCITATORY_MV
    mu_mv: float = DEFAULT_MU_MV
    sigma_per_mv: float = DEFAULT_SIGMA_PER_MV

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point: potentials (mV) and stability (all Jacobian eigenvalues with negative real part)."""

    v_mv: tuple[float, ...]
    stable: bool
    eigenvalues: tuple[complex, ...]


def _g(v, k: NeuronConstants):
    return 1.0 / (1.0 + np.exp(-k.sigma_per_mv * (v - k.mu_mv)))


def _bisect(f, lo: float, hi: float, tol: float = 1e-9) -> float:
    flo = f(lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if (fm < 0) == (flo < 0):
            lo, flo = mid, fm
        else:
            hi = mid
        if hi - lo < tol:
            break
    return 0.5 * (lo + hi)


def _roots(f, lo: float, hi: float, n: int = 20001) -> list[float]:
    grid = np.linspace(lo, hi, n)
    vals = f(grid)
    roots = [float(grid[i]) for i in np.flatnonzero(vals == 0.0)]
    for i in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0):
        roots.append(_bisect(f, float(grid[i]), float(grid[i + 1])))
    return sorted(roots)


def _self_circuit(w: float, k: NeuronConstants) -> Circuit:
    c = Circuit(name="self_conservation").add_neuron(
        "X", Role.INTER, cm=k.cm, gleak=k.gleak, vleak_mv=k.vleak_mv
    )
    return self_conservation(c, "X", w, reason="bifurcation analysis")


def _pair_circuit(w: float, k: NeuronConstants) -> Circuit:
    c = Circuit(name="conservation")
    for name in ("X", "Y"):
        c = c.add_neuron(name, Role.INTER, cm=k.cm, gleak=k.gleak, vleak_mv=k.vleak_mv)
    return conservation(c, "X", "Y", w, reason="bifurcation analysis")


def _with_constants(circuit: Circuit, k: NeuronConstants) -> Circuit:
    synapses = [
        s.__class__(
            **{**s.__dict__, "mu_mv": k.mu_mv, "sigma_per_mv": k.sigma_per_mv, "erev_mv": k.erev_mv}
        )
        for s in circuit.synapses
    ]
    return circuit.with_synapses(synapses)


def _jacobian_stability(circuit: Circuit, v: np.ndarray) -> tuple[bool, tuple[complex, ...]]:
    structure, params = compile_circuit(circuit)
    jac = jax.jacfwd(lambda x: vector_field(structure, params, x))(jnp.asarray(v, params.cm.dtype))
    eig = np.linalg.eigvals(np.asarray(jac, np.float64))
    return bool(np.all(eig.real < 0)), tuple(complex(e) for e in eig)


def self_conservation_fixed_points(
    w: float, constants: NeuronConstants = NeuronConstants()
) -> list[FixedPoint]:
    """Fixed points of a neuron with a self-excitatory synapse of weight ``w``, lowest first."""
    k = constants
    lo, hi = min(k.vleak_mv, k.erev_mv) - 1.0, max(k.vleak_mv, k.erev_mv) + 1.0

    def f(v):
        return k.gleak * (k.vleak_mv - v) + w * _g(v, k) * (k.erev_mv - v)

    circuit = _with_constants(_self_circuit(w, k), k)
    out = []
    for v in _roots(f, lo, hi):
        stable, eig = _jacobian_stability(circuit, np.array([v]))
        out.append(FixedPoint((v,), stable, eig))
    return out


def self_conservation_bifurcations(
    constants: NeuronConstants = NeuronConstants(),
) -> dict[str, float]:
    """The saddle-node weights of self-conservation: where W(V) (module docstring) has its local
    maximum (``w_upper``: above it only the active state is left) and local minimum (``w_lower``, the
    bifurcation: above it a strong self-synapse gives three fixed points), with the potentials.

    Found as roots of dW/dV, i.e. of N'(V) D(V) - N(V) D'(V) with N = G_L (V - E_L), D = g (E - V).
    """
    k = constants
    if not k.erev_mv > k.vleak_mv:
        raise ValueError("Self-conservation needs an excitatory reversal above the leak potential.")

    def dnum(v):
        g = _g(v, k)
        dg = k.sigma_per_mv * g * (1.0 - g)
        n, dn = k.gleak * (v - k.vleak_mv), k.gleak
        d, dd = g * (k.erev_mv - v), dg * (k.erev_mv - v) - g
        return dn * d - n * dd

    def weight(v):
        return k.gleak * (v - k.vleak_mv) / (_g(v, k) * (k.erev_mv - v))

    eps = 1e-6
    crit = _roots(dnum, k.vleak_mv + eps, k.erev_mv - eps, n=200001)
    if len(crit) != 2:
        raise ValueError(
            f"Expected a local maximum and minimum of W(V), found {len(crit)} extrema."
        )
    v_max, v_min = crit
    return {
        "w_lower": float(weight(v_min)),
        "v_lower_mv": float(v_min),
        "w_upper": float(weight(v_max)),
        "v_upper_mv": float(v_max),
    }


def conservation_nullclines(
    w: float, v_mv: np.ndarray, constants: NeuronConstants = NeuronConstants()
) -> tuple[np.ndarray, np.ndarray]:
    """The x-nullcline x = F(y) over ``v_mv`` as y, and (by symmetry) the y-nullcline y = F(x) over
    ``v_mv`` as x. Returns (F(v_mv), F(v_mv)); plot (F, v) and (v, F)."""
    k = constants
    gw = w * _g(np.asarray(v_mv, np.float64), k)
    f = (k.gleak * k.vleak_mv + gw * k.erev_mv) / (k.gleak + gw)
    return f, f


def conservation_fixed_points(
    w: float, constants: NeuronConstants = NeuronConstants()
) -> list[FixedPoint]:
    """Intersections of the two nullclines of a conservation pair (weight ``w`` both ways), with
    stability from the eigenvalues of the Jacobian (``jax.jacfwd``)."""
    k = constants
    lo, hi = min(k.vleak_mv, k.erev_mv) - 1.0, max(k.vleak_mv, k.erev_mv) + 1.0

    def F(u):
        gw = w * _g(u, k)
        return (k.gleak * k.vleak_mv + gw * k.erev_mv) / (k.gleak + gw)

    circuit = _with_constants(_pair_circuit(w, k), k)
    out = []
    for x in _roots(lambda u: F(F(u)) - u, lo, hi):
        y = float(F(x))
        stable, eig = _jacobian_stability(circuit, np.array([x, y]))
        out.append(FixedPoint((x, y), stable, eig))
    return out


def bifurcation_sweep(
    weights: np.ndarray | list[float], constants: NeuronConstants = NeuronConstants()
) -> dict:
    """The JSON-ready self-conservation sweep of ``wormjax analyze bifurcation --json``."""
    bif = self_conservation_bifurcations(constants)
    return {
        "constants": constants.as_dict(),
        "self_conservation": [
            {
                "weight": float(w),
                "fixed_points": [
                    {"v_mV": fp.v_mv[0], "stable": fp.stable}
                    for fp in self_conservation_fixed_points(float(w), constants)
                ],
            }
            for w in weights
        ],
        "bifurcation_weight": bif["w_lower"],
        "bifurcation_v_mV": bif["v_lower_mv"],
        "upper_bifurcation_weight": bif["w_upper"],
        "upper_bifurcation_v_mV": bif["v_upper_mv"],
    }
