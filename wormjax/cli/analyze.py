"""``wormjax analyze``: the analyses of paper Fig. 2 (operators, bifurcation) and the sensory ->
motor pathways of a circuit."""

from __future__ import annotations

import argparse

from wormjax.cli._common import (
    MAX_STEPS,
    _add_network_args,
    _CliError,
    _figure,
    _float_arg,
    _int_arg,
    _load_any,
    _seed_arg,
)

__all__ = ["add_parser"]


def _cmd_analyze_operators(args: argparse.Namespace) -> None:
    import json

    import jax

    from wormjax.analysis.operators import analyze_operators
    from wormjax.viz import plot_operator_analysis

    results = analyze_operators(jax.random.key(args.seed), n_steps=args.steps, n_trials=args.trials)
    summary = {}
    for name, r in results.items():
        pos_lag, pos = r.peak(+1.0, (0.0, float(r.lags_s[-1])))
        neg_lag, neg = r.peak(-1.0, (float(r.lags_s[0]), 0.0))
        summary[name] = {
            "corr_at_0": r.at(0.0),
            "corr_at_1s": r.at(1.0),
            "max": pos,
            "max_lag_s": pos_lag,
            "min": neg,
            "min_lag_s": neg_lag,
        }
    if args.out:
        _figure(lambda: plot_operator_analysis(results, args.out))
    if args.json:
        print(
            json.dumps(
                {
                    "seed": args.seed,
                    "steps": args.steps,
                    "trials": args.trials,
                    "operators": summary,
                }
            )
        )
        return
    print(f"{'operator':<18} {'c(0)':>6} {'c(1 s)':>7} {'max (lag s)':>14} {'min (lag s)':>14}")
    for name, x in summary.items():
        print(
            f"{name:<18} {x['corr_at_0']:>6.2f} {x['corr_at_1s']:>7.2f} "
            f"{x['max']:>6.2f} ({x['max_lag_s']:+.2f}) {x['min']:>6.2f} ({x['min_lag_s']:+.2f})"
        )
    if args.out:
        print(f"wrote {args.out}")


def _cmd_analyze_bifurcation(args: argparse.Namespace) -> None:
    import json

    import numpy as np

    from wormjax.analysis.fixed_points import bifurcation_sweep
    from wormjax.viz import plot_bifurcation

    weights = np.asarray(args.weights if args.weights else np.linspace(0.25, 5.0, 20), float)
    if np.any(weights < 0):
        raise _CliError("--weights must be >= 0")
    sweep = bifurcation_sweep(weights)
    if args.out:
        _figure(lambda: plot_bifurcation(path=args.out))
    if args.json:
        print(json.dumps(sweep))
        return
    print(
        f"self-conservation bifurcation at w* = {sweep['bifurcation_weight']:.6g} "
        f"(V = {sweep['bifurcation_v_mV']:.3f} mV); above w = "
        f"{sweep['upper_bifurcation_weight']:.6g} only the active state is left"
    )
    for row in sweep["self_conservation"]:
        fps = ", ".join(
            f"{fp['v_mV']:.2f} mV {'stable' if fp['stable'] else 'unstable'}"
            for fp in row["fixed_points"]
        )
        print(f"  w = {row['weight']:<8.4g} {fps}")
    if args.out:
        print(f"wrote {args.out}")


def _cmd_analyze_pathways(args: argparse.Namespace) -> None:
    from wormjax.analysis.pathways import sensory_motor_pathways

    circuit = _load_any(args.file, args.lenient, args.park)
    try:
        paths = sensory_motor_pathways(circuit, lateral=args.lateral, max_length=args.max_length)
    except ValueError as exc:
        raise _CliError(str(exc)) from None
    for path in paths:
        print(path)
    print(f"{len(paths)} sensory -> motor pathway(s)")


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``analyze`` and its analyses with the top-level ``subparsers``.

    Args:
        subparsers: The ``COMMAND`` sub-parsers of the ``wormjax`` parser.
    """
    analyze = subparsers.add_parser("analyze", help="the analyses of paper Fig. 2 and pathways")
    asub = analyze.add_subparsers(dest="analyze_command", required=True, metavar="WHAT")
    p = asub.add_parser("operators", help="random-pulse cross-correlation of each design operator")
    p.add_argument("--out", help="figure file (.png or .svg)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--seed", type=_seed_arg, default=0)
    p.add_argument(
        "--steps",
        type=_int_arg(301, MAX_STEPS, "longer than the largest lag, 3 s"),
        default=6000,
        help="10 ms ticks per trial (> 300)",
    )
    p.add_argument("--trials", type=_int_arg(1, 1024), default=16)
    p.set_defaults(run=_cmd_analyze_operators)
    p = asub.add_parser("bifurcation", help="fixed points of self-conservation against the weight")
    p.add_argument("--out", help="figure file (.png or .svg)")
    p.add_argument("--json", action="store_true", help="print one JSON object, nothing else")
    p.add_argument(
        "--weights",
        type=_float_arg(0.0),
        nargs="+",
        help="self-synapse weights (default: 20 from 0.25 to 5)",
    )
    p.set_defaults(run=_cmd_analyze_bifurcation)
    p = asub.add_parser("pathways", help="list every sensory -> motor pathway")
    _add_network_args(p)
    p.add_argument("--park", action="store_true", help="label the authors' park binding")
    p.add_argument("--lateral", action="store_true", help="allow moves within a layer")
    p.add_argument(
        "--max-length", type=_int_arg(1, 64), default=8, help="most synapses on a pathway"
    )
    p.set_defaults(run=_cmd_analyze_pathways)
