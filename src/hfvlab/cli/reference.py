"""The command-line reference (``docs/reference/cli.md``), generated from the ``hfvlab`` commands.

Walks the click commands that typer builds from :mod:`hfvlab.cli`, so that the page says what
the commands accept: ``hfvlab docs`` rewrites it, and a test fails when the page in the
repository differs from :func:`render`.
"""

from __future__ import annotations

import typer.main

from hfvlab.scenarios.reference import md_cell

HEADER = """# Command-line reference

Generated from the commands (`src/hfvlab/cli.py`) by `hfvlab docs`; do not edit by hand (a
test fails when this page and the commands differ). `hfvlab COMMAND --help` prints the same.

Every command that fails on bad input prints one line `hfvlab: error: ...` naming the file,
the field and the problem, and exits with code 2 without leaving files behind.
"""


def _default(p) -> str:
    if p.required:
        return "required"
    d = p.default
    if d is None or (isinstance(d, list | tuple) and not d):
        return ""
    if getattr(p, "is_flag", False):
        return "off" if not d else "on"
    return f"`{d}`"


def _name(p) -> str:
    # typer carries its own click, so parameters are told apart by their attributes
    if p.param_type_name == "argument":
        return f"`{p.name.upper()}` (argument)"
    opts = list(p.opts) + list(p.secondary_opts)
    many = " (repeatable)" if getattr(p, "multiple", False) else ""
    return ", ".join(f"`{o}`" for o in opts) + many


def render(app) -> str:
    """The whole page (Markdown) of the Typer ``app``, ending with one newline."""
    group = typer.main.get_command(app)
    out = [HEADER.rstrip(), ""]
    names = list(group.commands)  # the order in which the commands are defined
    out += ["Commands: " + ", ".join(f"[`{n}`](#hfvlab-{n})" for n in names) + ".", ""]
    for name in names:
        cmd = group.commands[name]
        args = [p.name.upper() for p in cmd.params if p.param_type_name == "argument"]
        usage = " ".join(["[OPTIONS]", *args])
        out += [f"## hfvlab {name}", "", " ".join((cmd.help or "").split()), "",
                f"    hfvlab {name} {usage}", ""]  # fmt: skip
        params = [p for p in cmd.params if p.name != "help"]
        if params:
            out += ["| argument or option | default | description |", "|---|---|---|"]
            for p in params:
                out.append(f"| {_name(p)} | {md_cell(_default(p))} | "
                           f"{md_cell(getattr(p, 'help', None) or '')} |")  # fmt: skip
            out.append("")
    return "\n".join(out).rstrip() + "\n"
