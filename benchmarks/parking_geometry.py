"""Which spot lengths a reverse S can park the P3-AT in: a kinematic search over the paths of the
scripted controller's family, without noise or latency, for the street of
``wormjax.tasks.rover.street`` (cars 0.5 m deep, curb 0.3 m behind them).

A path ends at the target pose (the band's centre, heading 0) and, traced back from it, is an arc
of radius ``r_out`` turning the heading up to ``phi``, a straight diagonal, and an arc of radius
``r_in`` turning it back to 0 at the lateral start distance; over every ``phi`` (20-85 deg),
``r_out`` (0.1-0.6 m) and ``r_in`` (0.2-0.8 m) and the widest and narrowest lateral start, the
script reports the largest clearance (footprint to cars and curb, m) that any path keeps, for spot
lengths of 1.3-2.3 rover lengths. Appends one JSON line to
``experiments/results/rover_geometry/results.jsonl``.

    python benchmarks/parking_geometry.py
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np

from wormjax.tasks.evaluation import run_record
from wormjax.tasks.rover.street import (
    BAND_M,
    CAR_WIDTH_M,
    ROBOT_HALF_LENGTH_M,
    ROBOT_HALF_WIDTH_M,
    ROBOT_LENGTH_M,
    TRAIN_RANGES,
)

OUT = Path(__file__).resolve().parents[1] / "experiments" / "results" / "rover_geometry"
_A, _B = ROBOT_HALF_LENGTH_M, ROBOT_HALF_WIDTH_M
_POINTS = np.array(
    [[_A, _B], [_A, -_B], [-_A, _B], [-_A, -_B], [_A, 0], [-_A, 0], [0, _B], [0, -_B]]
)


def clearance(spot_m: float, path: np.ndarray) -> float:
    """Smallest distance (m, along x to the cars or y to the curb) of the footprint's corners and
    edge midpoints on ``path`` (n, 3) in the target's frame (band from -BAND/2 to +BAND/2)."""
    row_edge, curb = BAND_M / 2, -BAND_M / 2
    car_bottom = row_edge - CAR_WIDTH_M
    x, y, t = path[:, 0:1], path[:, 1:2], path[:, 2:3]
    c, s = np.cos(t), np.sin(t)
    px = x + c * _POINTS[:, 0] - s * _POINTS[:, 1]
    py = y + s * _POINTS[:, 0] + c * _POINTS[:, 1]
    beside_cars = (py < row_edge) & (py > car_bottom - 1.0)
    to_cars = np.where(beside_cars, spot_m / 2 - np.abs(px), np.inf).min()
    return float(min(to_cars, (py - curb).min()))


def backward_path(phi, r_out, r_in, lateral, ds=0.005):
    """The path traced back from the target (see the module docstring), or None if the diagonal
    would be negative."""
    pts = [(0.0, 0.0, 0.0)]
    x = y = t = 0.0
    n = int(r_out * phi / ds) + 1
    for _ in range(n):
        t += phi / n
        x += np.cos(t) * r_out * phi / n
        y += np.sin(t) * r_out * phi / n
        pts.append((x, y, t))
    diag = (lateral - (r_in + r_out) * (1 - np.cos(phi))) / np.sin(phi)
    if diag < 0:
        return None
    n = int(diag / ds) + 1
    for _ in range(n):
        x += np.cos(t) * diag / n
        y += np.sin(t) * diag / n
        pts.append((x, y, t))
    n = int(r_in * phi / ds) + 1
    for _ in range(n):
        t -= phi / n
        x += np.cos(t) * r_in * phi / n
        y += np.sin(t) * r_in * phi / n
        pts.append((x, y, t))
    return np.array(pts)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--factors", type=float, nargs="+", default=[1.3, 1.5, 1.7, 1.8, 2.0, 2.3])
    p.add_argument("--out", default=str(OUT / "results.jsonl"))
    args = p.parse_args(argv)
    lo, hi = TRAIN_RANGES.lateral_gap_m
    laterals = [g + _B + BAND_M / 2 for g in (lo, hi)]  # start centre's distance from the target
    grid = list(
        itertools.product(
            np.deg2rad(np.arange(20, 90, 5)),
            [0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6],
            [0.2, 0.4, 0.6, 0.8],
        )
    )
    paths = {}
    for phi, r_out, r_in in grid:
        ps = [backward_path(phi, r_out, r_in, lat) for lat in laterals]
        if all(q is not None for q in ps):
            paths[(phi, r_out, r_in)] = ps
    best = {}
    for f in args.factors:
        spot = f * ROBOT_LENGTH_M
        scored = [(min(clearance(spot, q) for q in ps), k) for k, ps in paths.items()]
        c, (phi, r_out, r_in) = max(scored)
        best[str(f)] = {
            "spot_m": spot,
            "best_clearance_m": c,
            "phi_deg": float(np.rad2deg(phi)),
            "r_out_m": r_out,
            "r_in_m": r_in,
        }
        print(
            f"spot {f:.2f} L = {spot:.3f} m: best clearance {c * 100:+.1f} cm "
            f"(phi {np.rad2deg(phi):.0f} deg, r_out {r_out}, r_in {r_in})",
            flush=True,
        )
    rec = {
        "what": "kinematic reverse-S feasibility of spot lengths",
        "command": "python benchmarks/parking_geometry.py",
        "paths_searched": len(paths),
        "lateral_start_m": laterals,
        "results": best,
        **run_record(),
    }
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "a") as fh:
            fh.write(json.dumps(rec) + "\n")
    return rec


if __name__ == "__main__":
    main()
