"""The XLA flag that compiles each simulation loop as one CPU function (hfvlab._xla_flags)."""

import os
import subprocess
import sys

import pytest

from hfvlab._xla_flags import SMALL_LOOP_BYTES, SMALL_LOOP_KEY, add_small_loop_flag
from hfvlab.scenarios.build import build
from hfvlab.scenarios.schema import Scenario
from hfvlab.sim.engine import compiled_runner


def test_flag_is_added_to_other_flags_and_a_users_extra_options_win(monkeypatch):
    import hfvlab._xla_flags as xf

    monkeypatch.setattr(xf, "_jax_has_run", lambda: False)  # as in a fresh process
    env = {"XLA_FLAGS": "--xla_dump_to=/x"}
    assert add_small_loop_flag(env)
    assert env["XLA_FLAGS"] == (
        f"--xla_dump_to=/x --xla_backend_extra_options={SMALL_LOOP_KEY}={SMALL_LOOP_BYTES}"
    )
    mine = {"XLA_FLAGS": "--xla_backend_extra_options=foo=1"}
    assert not add_small_loop_flag(mine)
    assert mine["XLA_FLAGS"] == "--xla_backend_extra_options=foo=1"  # as the user set it


def test_too_late_gives_a_warning_and_changes_nothing():
    # this test process has run JAX computations, so XLA has read its flags already
    import jax.numpy as jnp

    jnp.ones(2).block_until_ready()
    env = {}
    with pytest.warns(UserWarning, match="import hfvlab first"):
        assert not add_small_loop_flag(env)
    assert env == {}


def test_the_engine_loop_is_compiled_as_one_function():
    # the pass marks each hoisted loop with this attribute; without the flag (XLA's 1-kB
    # default) the engine's loops stay loops of separate kernels
    if SMALL_LOOP_KEY not in os.environ.get("XLA_FLAGS", ""):
        pytest.fail("XLA_FLAGS lacks the small-loop threshold: was hfvlab imported first?")
    doc = {"duration": 0.1, "controller": "lqr", "envelopes": {"enforce": []}}
    b = build(Scenario.model_validate(doc))
    text = compiled_runner(b.controller, b.config).lower(b.setup).compile().as_text()
    assert 'xla_cpu_small_call="true"' in text


def test_import_sets_the_flag_in_a_fresh_process():
    code = "import os, hfvlab; print(os.environ['XLA_FLAGS'])"
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.strip() == (
        f"--xla_backend_extra_options={SMALL_LOOP_KEY}={SMALL_LOOP_BYTES}"
    )
