"""Write a run's best vector (``best.npy``) from its newest checkpoint, for a run stopped before it
wrote one (a signal, a lent machine's time limit): ``python benchmarks/best_from_checkpoint.py RUN``.
The vector is the optimiser state's ``best`` (the whole trainable vector), its cost printed."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import orbax.checkpoint as ocp


def main(run: str) -> None:
    folder = Path(run) / "checkpoints"
    steps = sorted(int(p.name) for p in folder.iterdir() if p.name.isdigit())
    if not steps:
        raise SystemExit(f"{folder}: no checkpoint")
    tree = ocp.PyTreeCheckpointer().restore(str((folder / str(steps[-1]) / "default").resolve()))
    state = tree["states"][int(tree["stage"])] if "stage" in tree else tree["states"][0]
    np.save(Path(run) / "best.npy", np.asarray(state["best"]))
    print(f"{run}: best.npy from checkpoint {steps[-1]}, cost {float(state['best_cost']):.6f}")


if __name__ == "__main__":
    main(sys.argv[1])
