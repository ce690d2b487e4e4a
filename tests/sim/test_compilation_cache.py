"""JAX's persistent compilation cache (hfvlab._cache): where it lives, how it is switched
off, and that a run loaded from it gives the records of a run compiled afresh."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from hfvlab._cache import ENV, cache_dir

ROOT = Path(__file__).resolve().parents[2]


def test_the_cache_directory_follows_the_environment(tmp_path):
    assert cache_dir({ENV: str(tmp_path)}) == tmp_path
    assert cache_dir({ENV: "off"}) is None
    assert cache_dir({ENV: ""}) is None
    assert cache_dir({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "hfvlab" / "jax"
    home = Path(os.path.expanduser("~"))
    assert cache_dir({}) == home / ".cache" / "hfvlab" / "jax"


RUN = textwrap.dedent(
    """
    import sys, hashlib
    import hfvlab, jax, numpy as np
    hits = []
    jax.monitoring.register_event_listener(
        lambda event, **kw: hits.append(event) if event.endswith("/cache_hits") else None)
    from hfvlab.scenarios.load import load_scenario
    from hfvlab.scenarios.build import build
    from hfvlab.sim.engine import simulate
    print("cache:", jax.config.jax_compilation_cache_dir)
    sc = load_scenario(sys.argv[1], ["duration=0.05"])
    b = build(sc, "lqr")
    recs, st = simulate(b.controller, b.config, b.setup)
    h = hashlib.sha256()
    for k in sorted(k for k in recs if k != "diag"):
        h.update(np.ascontiguousarray(np.asarray(recs[k])).tobytes())
    print("records:", h.hexdigest())
    print("hits:", len(hits))
    """
)


def _fly(cache, scenario):
    env = {**os.environ, ENV: str(cache), ENV + "_MIN_SECONDS": "0.5"}
    p = subprocess.run([sys.executable, "-c", RUN, scenario], env=env, capture_output=True,
                       text=True, cwd=ROOT, check=True)  # fmt: skip
    lines = dict(line.split(": ", 1) for line in p.stdout.splitlines() if ": " in line)
    return lines


def test_a_run_loaded_from_the_cache_equals_one_compiled_afresh(tmp_path):
    """The second process loads what the first stored (JAX's cache-hit events), and its
    records are the same to the last bit (a hash of every record array)."""
    scenario = str(ROOT / "scenarios" / "paper.toml")
    cache = tmp_path / "jax"
    first = _fly(cache, scenario)
    assert first["cache"] == str(cache)
    assert any(p.name.startswith("jit_run") for p in cache.iterdir()), "the loop not stored"
    assert first["hits"] == "0"
    second = _fly(cache, scenario)
    assert int(second["hits"]) >= 1  # the loop, at least, loaded rather than compiled
    assert second["records"] == first["records"]
