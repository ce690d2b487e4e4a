"""Bad input never reaches a traceback: one line naming the file, the field and the
problem, exit code 2, and nothing written. Property-based: any scenario document either
loads or raises the package's one-line error."""

import copy
import math
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.scenarios.load import ScenarioError, load_document, validate
from hfvlab.sim.budget import MAX_COUNT, BudgetError, check_memory, largest_batch, run_bytes

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
BASE = tomllib.loads(PAPER.read_text())


def _one_line_refusal(args, tmp_path, needle):
    out = tmp_path / "out"
    r = CliRunner().invoke(app, [*args, "--out", str(out)] if "--out" not in args else args)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.startswith("hfvlab: error:")]
    assert len(lines) == 1 and needle in lines[0], r.output
    assert "Traceback" not in r.output
    assert not out.exists()
    return lines[0]


@pytest.mark.parametrize("content,needle", [
    (b"\xff\xfe\x00\x01 binary", "not UTF-8 text"),
    (b"duration = 1\x00\n", "NUL bytes"),
    (b"duration = [1,\n", "not valid TOML"),
])  # fmt: skip
def test_a_file_that_is_no_toml_text_is_refused_in_one_line(tmp_path, content, needle):
    f = tmp_path / "bad.toml"
    f.write_bytes(content)
    line = _one_line_refusal(["run", str(f)], tmp_path, needle)
    assert str(f) in line


def test_a_directory_or_an_unreadable_file_is_refused_in_one_line(tmp_path, monkeypatch):
    _one_line_refusal(["run", str(tmp_path)], tmp_path, "is a directory")
    f = tmp_path / "locked.toml"
    f.write_text(PAPER.read_text())

    def denied(self):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "read_bytes", denied)  # root reads any file: simulate it
    _one_line_refusal(["run", str(f)], tmp_path, "cannot be read (Permission denied)")


@pytest.mark.parametrize("override,needle", [
    ("duration=[1,", "duration: Input should be a valid number"),
    ("=5", "KEY must be a dotted path"),
    ("a..b=5", "KEY must be a dotted path"),
    ("duration", "expected KEY=VALUE"),
    ("faults.Phi.7.sigma=1", "unknown key"),
])  # fmt: skip
def test_a_malformed_override_is_refused_in_one_line(tmp_path, override, needle):
    _one_line_refusal(["run", str(PAPER), "--set", override], tmp_path, needle)


def test_an_output_folder_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    args = ["run", str(PAPER), "--set", "duration=0.1", "--out", str(blocker / "sub")]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 2 and "is a file, not a directory" in r.output
    assert blocker.read_text() == ""


def test_resuming_a_folder_that_is_no_campaign_is_refused(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    base = ["montecarlo", str(PAPER), "--runs", "2", "--scheduler", "inline", "--resume"]
    r = CliRunner().invoke(app, [*base, "--out", str(empty)])
    assert r.exit_code == 2 and "no campaign.json to resume" in r.output
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "campaign.json").write_text("{not json")
    r = CliRunner().invoke(app, [*base, "--out", str(bad)])
    assert r.exit_code == 2 and "not a campaign's campaign.json" in r.output
    assert sorted(p.name for p in bad.iterdir()) == ["campaign.json"]
    r = CliRunner().invoke(app, ["replay", str(bad), "--run", "0"])
    assert r.exit_code == 2 and "not a campaign's campaign.json" in r.output


def test_a_run_too_long_or_too_fine_is_refused_before_it_is_built(tmp_path):
    # 1e7 s at 1 ms: 1e10 steps, over the 32-bit cap
    _one_line_refusal(["run", str(PAPER), "--set", "duration=1e7"], tmp_path,
                      f"exceed the cap of {MAX_COUNT}")  # fmt: skip
    # 1e6 s at 1 ms: 1e9 steps (under the cap), 1e8 records of ~90 numbers, twice: ~150 GB
    line = _one_line_refusal(
        ["run", str(PAPER), "--set", "duration=1e6"],
        tmp_path,
        "are available: raise log_interval, or shorten duration",
    )
    assert "GB per run" in line


def test_the_memory_budget_by_hand():
    """run_bytes: 8 bytes x (2 x records x (55 + n_c + n_diag) + 5 x noise samples). A
    300-s run logged every 10 steps at 1 ms: 30 001 records; PFCC's 26 states and 8
    diagnostics give 89 numbers a record; 300 002 noise samples."""
    b = run_bytes(300_000, 10, 300_002, 26, 8)
    assert b == 8 * (2 * 30_001 * 89 + 5 * 300_002)
    with pytest.raises(BudgetError, match="lower --batch"):
        check_memory(b, batch=10_000, available=8 << 30)
    check_memory(b, batch=16, available=8 << 30)
    assert largest_batch(b, 16, available=(1 << 30) + 3 * b) == 3
    assert largest_batch(b, 16, available=1 << 30) == 0


# ----- property-based: any document loads or is refused in one line -------------------------

SCALARS = st.one_of(
    st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(max_size=8), st.none(),
)  # fmt: skip
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6)  # fmt: skip


def _paths(doc, prefix=()):
    for k, v in doc.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from _paths(v, (*prefix, k))


PATHS = sorted(set(_paths(BASE)))
NAMES = st.one_of(st.sampled_from(PATHS), st.lists(st.text(min_size=1, max_size=6), min_size=1,
                                                   max_size=3).map(tuple))  # fmt: skip


def _none_to_remove(v):
    return v is None


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@given(st.lists(st.tuples(NAMES, VALUES), max_size=4))
def test_any_document_loads_or_is_refused_in_one_line(edits):
    doc = copy.deepcopy(BASE)
    for path, value in edits:
        node = doc
        for part in path[:-1]:
            if not isinstance(node.get(part), dict):
                node[part] = {}
            node = node[part]
        if _none_to_remove(value):
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    try:
        sc = validate(doc, "gen.toml")
    except ScenarioError as e:
        msg = str(e)
        assert msg.startswith("gen.toml: ") and "\n" not in msg
    else:
        assert math.isfinite(sc.duration) and sc.duration > 0


@settings(max_examples=100, deadline=None, derandomize=True)
@given(st.binary(max_size=64))
def test_any_bytes_load_as_a_document_or_are_refused_in_one_line(tmp_path_factory, data):
    f = tmp_path_factory.mktemp("b") / "x.toml"
    f.write_bytes(data)
    try:
        doc = load_document(f)
    except ScenarioError as e:
        assert str(e).startswith(str(f)) and "\n" not in str(e)
    else:
        assert isinstance(doc, dict)


@pytest.mark.parametrize("key,value,needle", [
    ("duration", math.inf, "duration: must be a finite number"),
    ("log_interval", math.inf, "log_interval: must be a finite number"),
    ("control_period", math.inf, "control_period: must be a finite number"),
    ("seed", 10**30, "seed: Input should be less than or equal to"),
])  # fmt: skip
def test_infinite_steps_and_huge_seeds_are_refused_in_one_line(key, value, needle):
    """Found by reading the validators after the property test: round(inf) raised an
    OverflowError, and a seed beyond 64 bits reached the PRNG."""
    doc = copy.deepcopy(BASE)
    doc[key] = value
    with pytest.raises(ScenarioError, match=needle) as e:
        validate(doc, "gen.toml")
    assert "\n" not in str(e.value)
