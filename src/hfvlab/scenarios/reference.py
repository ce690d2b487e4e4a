"""The scenario reference (``docs/reference/scenario-reference.md``), generated from the
pydantic schema.

Every table and key of a scenario file, with its type, default, constraints and description,
walked from :class:`hfvlab.scenarios.schema.Scenario`, so that the page cannot drift from
what is validated: ``hfvlab docs`` rewrites it, and a test fails when the page in the
repository differs from :func:`render`.
"""

from __future__ import annotations

import types
import typing

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from hfvlab.scenarios.load import _toml_value
from hfvlab.scenarios.schema import Scenario

HEADER = """# Scenario reference

Generated from the schema (`src/hfvlab/scenarios/schema.py`) by `hfvlab docs`; do not edit by
hand (a test fails when this page and the schema differ).

A scenario is one TOML file; every key is optional and takes the default below. Unknown keys
are refused, and a bad value is reported as one line naming the file, the field (dotted path,
list elements by index) and the problem, with exit code 2. Any key can be overridden on the
command line with `--set dotted.key=VALUE` (the value is read as TOML). Units are those of the
model (ft, s, rad) unless the key's name says otherwise (`_deg`, `_deg_s`).

`scenarios/paper.toml` is the setup of the paper's §5 and says, for each value the paper does
not give, that it is a choice. The vehicle `parker2007` has assumed flexible-mode and canard
data (docs/reference/vehicle.md); `parker2007-rigid` uses confirmed data only.
"""


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Literal:
        return " \\| ".join(_toml_value(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        some = [a for a in args if a is not type(None)]
        text = " or ".join(_type_name(a) for a in some)
        return text + " (optional)" if len(some) < len(args) else text
    if origin in (list, tuple):
        inner = ", ".join(_type_name(a) for a in args if a is not Ellipsis)
        return f"array of {inner}" if origin is list else f"[{inner}]"
    if origin is dict:
        return f"table of {_type_name(args[0])} → {_type_name(args[1])}" if args else "table"
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return "table"
    return {float: "float", int: "integer", str: "string", bool: "boolean",
            dict: "table"}.get(tp, getattr(tp, "__name__", str(tp)))  # fmt: skip


def _default(field) -> str:
    if field.default_factory is not None:
        v = field.default_factory()
    elif field.default is PydanticUndefined:
        return "required"
    else:
        v = field.default
    if isinstance(v, BaseModel):
        return "(table)"
    if isinstance(v, list) and not v:
        return "`[]` (none)"
    if v is None:
        return "unset"
    return f"`{_toml_value(v)}`"


def _constraints(field) -> str:
    out = []
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
            v = getattr(m, attr, None)
            if v is not None:
                out.append(f"{sym} {v:g}")
    return ", ".join(out)


def _models_in(tp):
    """The pydantic models a field holds: itself, or the element of a list or dict."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    return [a for a in typing.get_args(tp) if isinstance(a, type) and issubclass(a, BaseModel)]


def md_cell(text: str) -> str:
    """Text for one cell of a Markdown table (a ``|`` would end the cell)."""
    return " ".join(text.split()).replace("|", "\\|")


def _section(model: type[BaseModel], path: str, level: int, array: bool, out: list,
             members: list | None = None) -> None:  # fmt: skip
    """One table of the file (and, recursively, the tables inside it). ``members``: the
    (name, default) of the fields of the parent that share this table's type, documented
    together under the path ``parent.X``."""
    shown = f"[[{path}]]" if array else f"[{path}]"
    out += ["", "#" * level + (f" `{shown}`" if path else " Top-level keys"), ""]
    doc = model.__dict__.get("__doc__")  # the model's own docstring, not an inherited one
    if path and doc:
        out += [" ".join(doc.split()), ""]
    if array:
        out += ["An array of tables; a single table is read as an array of one.", ""]
    if members and len(members) > 1:
        x = path.rsplit(".", 1)[-1]
        out += [f"`{x}` is one of " + ", ".join(f"`{n}`" for n, _ in members) + ".", ""]
    defaults = [(n, d) for n, d in members or [] if isinstance(d, BaseModel)]
    if defaults:
        out += ["Defaults:", ""]
        out += [f"* `{n}`: `{_toml_value(d.model_dump(mode='python'))}`" for n, d in defaults]
        out += [""]
    rows = []
    subs: list = []  # (model, is_list, [(field name, default)])
    for name, f in model.model_fields.items():
        inner = _models_in(f.annotation)
        if inner and typing.get_origin(f.annotation) is not dict:
            is_list = typing.get_origin(f.annotation) is list
            dflt = f.default_factory() if f.default_factory is not None else f.default
            if subs and subs[-1][0] is inner[0] and subs[-1][1] == is_list:
                subs[-1][2].append((name, dflt))
            else:
                subs.append((inner[0], is_list, [(name, dflt)]))
            continue
        rows.append(f"| `{name}` | {md_cell(_type_name(f.annotation))} | {md_cell(_default(f))} | "
                    f"{_constraints(f)} | {md_cell(f.description or '')} |")  # fmt: skip
    if rows:
        out += ["| key | type | default | constraint | description |", "|---|---|---|---|---|"]
        out += rows
    for m, is_list, group in subs:
        leaf = group[0][0] if len(group) == 1 else ("Y" if ".X" in path else "X")
        sub_path = f"{path}.{leaf}" if path else leaf
        # the defaults of a table that has one per field (the envelopes) are shown; those
        # of a table whose default is its own keys' defaults are in its rows already
        shown_defaults = [(n, d) for n, d in group
                          if isinstance(d, BaseModel) and not _is_plain_default(m, d)]  # fmt: skip
        listed = group if len(group) > 1 else shown_defaults
        _section(m, sub_path, min(level + 1, 4), is_list, out, listed)


def _is_plain_default(model: type[BaseModel], value: BaseModel) -> bool:
    try:
        return model().model_dump() == value.model_dump()
    except Exception:  # a model with required keys has no plain default
        return False


def render() -> str:
    """The whole page (Markdown), ending with one newline."""
    out = [HEADER.rstrip()]
    _section(Scenario, "", 2, False, out)
    out += ["", "## Cross-field checks", "",
            "* `dt` divides `duration`; `log_interval` is a multiple of `dt` and divides "
            "`duration`; `control_period` is a multiple of `dt`.",
            "* `actuators.Phi_min` < `actuators.Phi_max`; a fault window's `t_end` > "
            "`t_begin`; an elevator fault gives `bias_deg`, a Φ fault `bias`.",
            "* The fault windows of one actuator do not overlap; Remark 1: at no time are both "
            "elevators in total loss (`sigma = 0`).",
            "* The initial compensated error of each enforced state lies inside its envelope "
            "at t = 0 (checked when the run is built).",
            "* `uncertainty.sigma` and the `coefficients` lists name coefficients of "
            "`hfvlab.vehicle.parameters.COEFFICIENT_NAMES`.",
            "* A controller's gains (`[gains.NAME]`, `[controller.params]`) are checked "
            "against its `default_params()`: an unknown gain, or a missing one that has no "
            "default, is refused (docs/guide/custom-controllers.md)."]  # fmt: skip
    text = "\n".join(out)
    while "\n\n\n" in text:  # one blank line between blocks
        text = text.replace("\n\n\n", "\n\n")
    return text + "\n"
