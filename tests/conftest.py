import os
import sys

# the oracle and helpers live beside the tests
sys.path.insert(0, os.path.dirname(__file__))
os.environ.setdefault("MPLBACKEND", "Agg")

# The suite compiles far more than it simulates (short runs, each kernel compiled in several
# processes: CLI, examples, Dask workers, which inherit this environment), so it runs XLA's
# backend at optimisation level 0: the whole suite took 18.7 min instead of 32.6 min on the
# same machine, the big kernels compile in 7-9 s instead of 27-31 s, and a 60-s PFCC run
# takes 2.4 s instead of 0.8 s (docs/decisions.md). Benchmarks and users keep XLA's default;
# an XLA_FLAGS that already sets the level wins. It must be set before JAX's first
# computation, which is why it comes before the import of hfvlab.
if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0"
    ).strip()

# One compilation cache for the whole suite (hfvlab._cache): its pytest workers, CLI calls,
# examples and Dask workers compile many loops alike. It lives beside the suite, not in the
# user's cache, so that a run of the suite starts from what the suite itself stored.
os.environ.setdefault(
    "HFVLAB_JAX_CACHE", os.path.join(os.path.dirname(__file__), "..", ".pytest_cache", "hfvlab-jax")
)

import hfvlab  # noqa: E402,F401  (switches JAX to float64 before any test)
