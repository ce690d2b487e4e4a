"""JAX's persistent compilation cache, on by default for every process that imports hfvlab.

A simulation loop compiles in seconds and runs in about as long, and the same loop is
compiled again by every process that flies it: each Dask worker of a campaign, each
generation of a tuning, each CLI call, each test worker. With the cache on, the first
compile is stored on disk and the others load it (docs/decisions.md gives the measurement).
A loaded executable is the compiled code itself, so results are the same to the last bit.

``HFVLAB_JAX_CACHE`` names the directory; ``off`` (or an empty value) switches the cache
off. ``HFVLAB_JAX_CACHE_MIN_SECONDS`` sets the shortest compile that is stored. The default
directory is ``$XDG_CACHE_HOME/hfvlab/jax``, else ``~/.cache/hfvlab/jax``. A directory set
through JAX's own ``jax_compilation_cache_dir`` wins. A directory that cannot be created
leaves the cache off: it saves time, and nothing depends on it. The cache is not bounded
(JAX's bound needs a lock package hfvlab does not depend on); an executable is a few MB, and
deleting the directory is always safe.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV = "HFVLAB_JAX_CACHE"
# [s] compiles shorter than this are not stored: the small jits of a build cost less to
# compile than to look up
MIN_COMPILE_SECONDS = 0.5


def cache_dir(environ=os.environ) -> Path | None:
    """The cache directory this environment asks for, or None for no cache."""
    value = environ.get(ENV)
    if value is not None:
        return None if value.strip().lower() in ("", "off") else Path(value).expanduser()
    base = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hfvlab" / "jax"


def enable_compilation_cache(environ=os.environ) -> Path | None:
    """Point JAX's persistent compilation cache at :func:`cache_dir`; return the directory,
    or None when the cache stays off (asked so, set by the user already, or not writable)."""
    import jax

    if jax.config.jax_compilation_cache_dir:
        return None
    path = cache_dir(environ)
    if path is None:
        return None
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(path, os.W_OK):
        return None
    jax.config.update("jax_compilation_cache_dir", str(path))
    try:
        least = float(environ.get(ENV + "_MIN_SECONDS", MIN_COMPILE_SECONDS))
    except ValueError:
        least = MIN_COMPILE_SECONDS
    jax.config.update("jax_persistent_cache_min_compile_time_secs", max(least, 0.0))
    return path
