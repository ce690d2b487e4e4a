"""Reading scenario files, dotted overrides, and one-line error messages.

Overrides: ``--set KEY=VALUE`` with KEY a dotted path into the TOML document
(``duration=20``, ``faults.elevator1.sigma=0.5``, ``disturbances.gauss_markov.enabled=false``,
``gains.pfcc.kappa_h1=6``; a list element by its index, ``faults.Phi.0.sigma=0.7``). VALUE is
read as a TOML value (numbers, booleans, ``inf``, quoted strings, arrays); anything that is not
valid TOML is taken as a plain string.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from pydantic import ValidationError

from hfvlab.scenarios.schema import Scenario


class ScenarioError(ValueError):
    """Bad scenario input; ``str()`` is one line naming the file, the field and the problem."""

    def __init__(self, source: str, field: str, message: str):
        self.source, self.field, self.message = source, field, message
        super().__init__(f"{source}: {field}: {message}" if field else f"{source}: {message}")


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_override(doc: dict, key: str, value, source: str = "--set") -> None:
    """Set ``doc[k1][k2]... = value`` for the dotted ``key``; creates missing tables.

    A table that stands for a single list element (a fault window written as ``[faults.X]``)
    may be addressed with index 0, and a one-element list by its element's keys.
    """
    parts = key.split(".")
    node = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if part.isdigit():
                idx = int(part)
                if idx >= len(node):
                    raise ScenarioError(source, key, f"no list element {part}")
                if last:
                    node[idx] = value
                    return
                node = node[idx]
                continue
            if len(node) == 1 and isinstance(node[0], dict):
                node = node[0]
            else:
                raise ScenarioError(source, key, f"{part!r} needs a list index before it")
        if not isinstance(node, dict):
            raise ScenarioError(source, key, "is not a table")
        if part.isdigit() and part == "0" and not last:
            continue  # the table itself is element 0
        if last:
            node[part] = value
            return
        if part not in node or not isinstance(node[part], dict | list):
            node[part] = {}
        node = node[part]


def parse_overrides(items: list[str] | None) -> list[tuple[str, object]]:
    out = []
    for it in items or []:
        if "=" not in it:
            raise ScenarioError("--set", it, "expected KEY=VALUE")
        k, v = it.split("=", 1)
        k = k.strip()
        if not all(part and (part.replace("_", "").replace("-", "").isalnum())
                   for part in k.split(".")):  # fmt: skip
            raise ScenarioError("--set", it, "KEY must be a dotted path of names, such as "
                                "faults.elevator1.sigma")  # fmt: skip
        out.append((k, _parse_value(v.strip())))
    return out


def _format_loc(loc) -> str:
    parts = []
    for p in loc:
        if isinstance(p, int):
            parts.append(str(p))
        elif p in ("function-after", "function-before") or "[" in str(p):
            continue
        else:
            text = str(p)
            # a key of odd characters is quoted, so that the message stays one line
            ok = text and text.isprintable() and not any(c.isspace() for c in text)
            parts.append(text if ok else repr(text))
    return ".".join(parts)


def validate(doc: dict, source: str) -> Scenario:
    """Validate a scenario document; raise :class:`ScenarioError` with the first problem."""
    try:
        return Scenario.model_validate(doc)
    except ValidationError as e:
        err = e.errors()[0]
        field = _format_loc(err["loc"])
        msg = err["msg"].removeprefix("Value error, ")
        head, sep, rest = msg.partition(": ")
        if sep and head.replace("_", "").replace(".", "").isalnum() and " " not in head:
            # a model-level check names its own field: "dt: ..." -> field dt
            field = f"{field}.{head}" if field else head
            msg = rest
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        elif (
            "input" in err
            and err["type"] not in ("missing",)
            and not isinstance(err["input"], dict)
        ):
            msg = f"{msg} (got {err['input']!r})"
        raise ScenarioError(source, field or "(top level)", msg) from None


def load_document(path: str | Path) -> dict:
    """The TOML document of a scenario file; any problem with the file is one
    :class:`ScenarioError` line (missing, a directory, unreadable, not UTF-8, not TOML)."""
    p = Path(path)
    if p.is_dir():
        raise ScenarioError(str(path), "", "is a directory, not a scenario file")
    if not p.is_file():
        raise ScenarioError(str(path), "", "no such file")
    try:
        data = p.read_bytes()
    except OSError as e:
        why = e.strerror or type(e).__name__
        raise ScenarioError(str(path), "", f"cannot be read ({why})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(str(path), "", f"not UTF-8 text (byte {e.start}): a scenario is a "
                                           "TOML text file") from None  # fmt: skip
    if "\x00" in text:
        raise ScenarioError(str(path), "", "holds NUL bytes: a scenario is a TOML text file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(str(path), "", f"not valid TOML ({e})") from None


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file."""
    doc = load_document(path)
    for k, v in parse_overrides(overrides):
        apply_override(doc, k, v)
    return validate(doc, str(path))


def scenario_to_toml(sc: Scenario) -> str:
    """The resolved scenario as TOML text (stored with every result)."""
    return _dumps(sc.model_dump(mode="python"))


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if v is None:
        return '""'
    raise TypeError(f"cannot write {type(v)} to TOML")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else f'"{k}"'


def _dumps(d: dict, prefix: str = "") -> str:
    lines, tables = [], []
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict) or (
            isinstance(v, list) and v and all(isinstance(x, dict) for x in v)
        ):
            tables.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_toml_value(v)}")
    out = "\n".join(lines)
    for k, v in tables:
        name = f"{prefix}{_key(k)}"
        if isinstance(v, list):
            for item in v:
                out += f"\n\n[[{name}]]\n" + _dumps(item, f"{name}.")
        else:
            out += f"\n\n[{name}]\n" + _dumps(v, f"{name}.")
    return out.strip() + "\n"


def as_flown(sc: Scenario, controller: str | None) -> Scenario:
    """The scenario with ``controller`` (a spec, or None: the scenario's own) as its
    controller, so that the stored scenario reruns the controller that flew.

    ``[controller.params]`` belong to the scenario's own controller and are dropped when
    another one flies; every ``[gains.NAME]`` table stays.
    """
    if controller is None or controller == sc.controller.name:
        return sc
    return sc.model_copy(update={"controller": sc.controller.model_copy(
        update={"name": controller, "params": {}})})  # fmt: skip
