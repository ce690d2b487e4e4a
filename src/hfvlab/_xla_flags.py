"""The XLA flag that compiles each simulation loop as one CPU function.

XLA's CPU runtime runs a compiled loop as a sequence of kernels, one call per fused group of
operations. An RK4 step of the closed loop is about 90 such groups for LQR and 345 for PFCC,
each on a handful of scalars, so the calls' fixed cost, not the arithmetic, sets the speed.
XLA hoists a ``while`` loop that accesses fewer bytes than a threshold (1 kB by default) into
a single compiled function instead. The engine's loops access a few MB (the held noise
samples, the fault windows, the records of a log block), so hfvlab raises the threshold.
The measured effect is in docs/decisions.md (``benchmarks/engine.py`` prints it).

``xla_backend_extra_options`` is a map of backend options: a key that a jaxlib does not know
is ignored there, so the flag is safe across the pinned versions (an unknown top-level flag
would abort the process). Nothing is changed when ``XLA_FLAGS`` already sets
``xla_backend_extra_options``: the user's setting wins, and
``XLA_FLAGS=--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1024``
restores XLA's default.
"""

from __future__ import annotations

import os
import sys
import warnings

SMALL_LOOP_KEY = "xla_cpu_small_while_loop_byte_threshold"
# bytes: above any loop of the engine (a 64-member batch chunk of records is ~40 MB)
SMALL_LOOP_BYTES = 10**12


def add_small_loop_flag(environ=os.environ) -> bool:
    """Add the small-loop threshold to ``XLA_FLAGS`` unless backend extra options are set.

    Returns True when the flag was added. It acts only if no JAX computation has run yet in
    the process (XLA reads its flags once, at the first); hfvlab calls it on import.
    """
    flags = environ.get("XLA_FLAGS", "")
    if "xla_backend_extra_options" in flags:
        return False
    if _jax_has_run():
        warnings.warn(
            "hfvlab was imported after JAX ran a computation: XLA has read its flags, and "
            "simulations run several times slower; import hfvlab first (docs/decisions.md)",
            stacklevel=3,
        )
        return False
    extra = f"--xla_backend_extra_options={SMALL_LOOP_KEY}={SMALL_LOOP_BYTES}"
    environ["XLA_FLAGS"] = f"{flags} {extra}".strip()
    return True


def _jax_has_run() -> bool:
    """Whether JAX's backends exist already (then XLA_FLAGS has been read)."""
    if "jax" not in sys.modules:
        return False
    try:
        from jax._src import xla_bridge

        return bool(xla_bridge.backends_are_initialized())
    except (ImportError, AttributeError):  # a private helper: absent means unknown
        return False
