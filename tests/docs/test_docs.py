"""The pages generated from the code are current, and the quickstart's scenario runs as the
page says."""

import math
import re
import typing
from pathlib import Path

import numpy as np
import xarray as xr
from pydantic import BaseModel
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.cli.reference import render as render_cli
from hfvlab.scenarios.reference import render as render_scenario
from hfvlab.scenarios.schema import Scenario

ROOT = Path(__file__).resolve().parents[2]


def test_scenario_reference_is_current():
    page = (ROOT / "docs" / "reference" / "scenario-reference.md").read_text()
    assert page == render_scenario(), (
        "docs/reference/scenario-reference.md is stale: run `hfvlab docs`"
    )


def test_cli_reference_is_current():
    page = (ROOT / "docs" / "reference" / "cli.md").read_text()
    assert page == render_cli(app), "docs/reference/cli.md is stale: run `hfvlab docs`"


def _keys(model: type[BaseModel]):
    for name, f in model.model_fields.items():
        yield name
        for a in (f.annotation, *typing.get_args(f.annotation)):
            if isinstance(a, type) and issubclass(a, BaseModel):
                yield from _keys(a)


def test_scenario_reference_names_every_key_of_the_schema():
    """Independent of the renderer: every field of every model appears, as a key of a table
    (`key`) or as a segment of a table's heading ([a.key], [[a.key]])."""
    page = render_scenario()
    heads = re.findall(r"^#+ `\[\[?([A-Za-z0-9_.]+)\]\]?`", page, flags=re.M)
    segments = {seg for h in heads for seg in h.split(".")}
    missing = sorted({k for k in _keys(Scenario) if f"`{k}`" not in page and k not in segments})
    assert not missing, missing


def quickstart_scenario() -> str:
    text = (ROOT / "docs" / "guide" / "quickstart.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1, "the quickstart has one scenario"
    return blocks[0]


def test_the_quickstart_scenario_runs_with_its_stuck_elevator(tmp_path):
    """The page's scenario, shortened (the fault moved to 0.3 s), runs as written: elevator 2
    sits at the stuck angle the page gives from the fault on (eq. (6) with sigma = 0)."""
    body = quickstart_scenario()
    stuck = float(re.search(r"bias_deg\s*=\s*([-0-9.]+)", body).group(1))
    f = tmp_path / "stuck.toml"
    f.write_text(body)
    sets = ["--set", "duration=0.6", "--set", "faults.elevator2.t_begin=0.3"]
    r = CliRunner().invoke(app, ["run", str(f), "--out", str(tmp_path / "o"), *sets])
    assert r.exit_code == 0, r.output
    ds = xr.open_dataset(next((tmp_path / "o").glob("*.nc")))
    t = ds["t"].values
    after = t >= 0.3 + 1e-9
    np.testing.assert_allclose(ds["delta2"].values[after], math.radians(stuck), atol=1e-12)
    assert np.all(ds["fault_sigma_elevator2"].values[t < 0.3 - 1e-9] == 1.0)
    assert ds.attrs["status"] in r.output


def test_the_readme_example_runs_and_the_readme_stays_short():
    """The README's Python block, shortened to 1 s of flight, runs as written; the README
    holds at most 700 words (the front door's budget)."""
    import contextlib
    import io

    text = (ROOT / "README.md").read_text()
    assert len(text.split()) <= 700
    block = re.findall(r"```python\n(.*?)```", text, flags=re.S)[0]
    assert '"duration=20"' in block
    code = block.replace('"duration=20"', '"duration=1"').replace(
        '"scenarios/paper.toml"', repr(str(ROOT / "scenarios" / "paper.toml"))
    )
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(code, "README.md", "exec"), {})
    assert buf.getvalue().startswith("{'status': ")


def test_no_hand_written_page_is_over_400_lines():
    generated = {"cli.md", "scenario-reference.md", "status.md"}
    long = [str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md")
            if "notebook" not in p.parts and p.name not in generated
            and len(p.read_text().splitlines()) > 400]  # fmt: skip
    assert not long, long
