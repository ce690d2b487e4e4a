"""The ``hfvlab`` command line, one module per group of commands.

Every command that fails on bad input prints one line ``hfvlab: error: ...`` naming what is
wrong and exits with code 2, without a traceback and without leaving files behind.
"""

from __future__ import annotations

import importlib

from hfvlab.cli._common import app, fail

# each module registers its commands on ``app``; this order is that of ``hfvlab --help``
for _module in ("flight", "diagnose", "numerics", "study", "campaign", "docs"):
    importlib.import_module(f"hfvlab.cli.{_module}")

__all__ = ["app", "fail", "main"]


def main() -> None:  # pragma: no cover - console entry for python -m
    app()
