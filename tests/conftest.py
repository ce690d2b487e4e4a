import os
import sys

# the oracle and helpers live beside the tests
sys.path.insert(0, os.path.dirname(__file__))
os.environ.setdefault("MPLBACKEND", "Agg")

import hfvlab  # noqa: E402,F401  (switches JAX to float64 before any test)
