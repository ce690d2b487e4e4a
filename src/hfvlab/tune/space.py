"""The gain space a tuner searches: declared by each controller next to its defaults
(``tuning_space()``), or given in a TOML file (``--space FILE``).

A space file holds one table per gain::

    [space]
    kappa_V2 = { low = 0.5, high = 50.0, log = true }
    "observer_omega.1" = { low = 1.0, high = 100.0, log = true }

``gain.K`` names element K of a list-valued gain.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from hfvlab.control.base import AbstractController, ControllerError, GainRange


class SpaceError(ValueError):
    """A gain space that cannot be searched (the message names the file and the gain)."""


def _split(name: str) -> tuple[str, int | None]:
    head, _, tail = name.rpartition(".")
    if head and tail.isdigit():
        return head, int(tail)
    return name, None


def read_space_file(path: str) -> dict[str, GainRange]:
    """The ``[space]`` table of a TOML file."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise SpaceError(f"{path}: cannot be read as text ({type(e).__name__})") from None
    except tomllib.TOMLDecodeError as e:
        raise SpaceError(f"{path}: not valid TOML ({e})") from None
    table = doc.get("space")
    if not isinstance(table, dict) or not table:
        raise SpaceError(f"{path}: space: needs a [space] table with one entry per gain")
    out = {}
    for name, v in table.items():
        if (
            not isinstance(v, dict)
            or set(v) - {"low", "high", "log"}
            or not {"low", "high"} <= set(v)
        ):
            raise SpaceError(f"{path}: space.{name}: expected {{ low = a, high = b, log = bool }}")
        try:
            out[name] = GainRange(float(v["low"]), float(v["high"]), bool(v.get("log", False)))
        except (TypeError, ValueError, ControllerError) as e:
            raise SpaceError(f"{path}: space.{name}: {e}") from None
    return out


def load_space(ctrl: AbstractController, defaults: dict, space_file: str | None):
    """The space to search for ``ctrl`` (its own, or the file's), checked against the gains
    the controller accepts (``defaults``, its resolved parameters)."""
    source = space_file or f"{ctrl.name}.tuning_space()"
    space = read_space_file(space_file) if space_file else dict(ctrl.tuning_space())
    if not space:
        raise SpaceError(f"controller {ctrl.name!r} declares no tuning_space(); give --space FILE")
    for name in space:
        key, k = _split(name)
        if key not in defaults:
            raise SpaceError(f"{source}: {name}: controller {ctrl.name!r} has no gain {key!r}")
        v = defaults[key]
        if k is None and not (isinstance(v, int | float) and not isinstance(v, bool)):
            raise SpaceError(f"{source}: {name}: is not a number (default {v!r})")
        if k is not None and not (isinstance(v, list | tuple) and k < len(v)):
            raise SpaceError(f"{source}: {name}: {key!r} has no element {k}")
    return space


def value_of(defaults: dict, name: str) -> float:
    """The default of gain ``name`` (an element of a list-valued gain as ``gain.K``)."""
    key, k = _split(name)
    v = defaults[key]
    if k is None:
        return float(v)
    return float(v[k])


def start_point(space: dict[str, GainRange], defaults: dict) -> dict[str, float]:
    """The controller's own gains, moved into the space where they lie outside it: the
    first trial of every search."""
    out = {}
    for name, r in space.items():
        v = value_of(defaults, name)
        out[name] = min(max(v, r.low), r.high) if math.isfinite(v) else r.low
    return out


def as_gains(values: dict[str, float], defaults: dict) -> dict:
    """A ``[gains.NAME]`` table from searched values: list elements rejoin their lists,
    filled from ``defaults``."""
    out: dict = {}
    for name, v in values.items():
        key, k = _split(name)
        if k is None:
            out[key] = float(v)
        else:
            lst = out.setdefault(key, [float(x) for x in defaults[key]])
            lst[k] = float(v)
    return out
