"""RNN baselines (TDNN, NARX, LSTM) trained to imitate a DO network: the paper's Table I."""

from wormjax.tasks.rnn_baselines.models import (
    PAPER_LAYOUT,
    PAPER_MODELS,
    PAPER_PARAMS,
    PAPER_RMSD,
    Baseline,
    BaselineParkPolicy,
    BaselineSpec,
    Normalizer,
    count_params,
    paper_layout_params,
)

__all__ = [
    "PAPER_LAYOUT",
    "PAPER_MODELS",
    "PAPER_PARAMS",
    "PAPER_RMSD",
    "Baseline",
    "BaselineParkPolicy",
    "BaselineSpec",
    "Normalizer",
    "count_params",
    "paper_layout_params",
]
