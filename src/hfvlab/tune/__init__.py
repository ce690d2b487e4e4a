"""Tuning controllers on many draws with a fixed budget (``hfvlab tune``), on Optuna."""

from .score import run_score, trial_score
from .space import load_space, start_point
from .tuner import TuneError, TuneSpec, run_tuning

__all__ = [
    "TuneError",
    "TuneSpec",
    "load_space",
    "run_score",
    "run_tuning",
    "start_point",
    "trial_score",
]
