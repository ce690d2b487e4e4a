"""The status page: generated from docs/status.json, never stale, and fed by the headline
files that the study, campaigns and tuning runs write."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hfvlab.analysis.status import (
    HEADLINE,
    StatusError,
    drop_record,
    record,
    render,
    render_file,
    write_headline,
)
from hfvlab.campaign.campaign import CampaignSpec
from hfvlab.campaign.summary import campaign_headline
from hfvlab.cli import app

ROOT = Path(__file__).resolve().parents[2]


def test_status_page_is_current():
    page = (ROOT / "docs" / "status.md").read_text()
    assert page == render_file(ROOT / "docs" / "status.json"), (
        "docs/status.md is stale: run `hfvlab docs`"
    )


def _rows():
    """Four made-up campaign rows of one controller: two ok (one clean), two ended."""
    base = dict(controller="pfcc", clean=False, event_time=float("nan"), status="ok")
    return [
        {**base, "run": 0, "clean": True},
        {**base, "run": 1},
        {**base, "run": 2, "status": "left_envelope", "event_time": 2.0},
        {**base, "run": 3, "status": "diverged", "event_time": 4.0},
    ]


def test_a_campaign_headline_is_recorded_with_its_commit_and_rendered(tmp_path):
    spec = CampaignSpec(runs=4, controllers=("pfcc",), seed=5, batch=4)
    head = campaign_headline(_rows(), spec, "hfvlab montecarlo x.toml --runs 4")
    # counted by hand from _rows(): 2 ok, 1 clean, median of the event times 2 and 4 is 3
    r = head["controllers"]["pfcc"]
    assert (r["n"], r["ok"], r["clean"], r["violation"], r["diverged"]) == (4, 2, 1, 1, 1)
    assert r["median_event_time"] == 3.0
    folder = tmp_path / "mc"
    folder.mkdir()
    write_headline(folder, head)
    status = tmp_path / "status.json"
    doc = record(status, "campaign-a", folder, "abc1234", "2026-12-19")
    assert json.loads(status.read_text()) == doc
    page = render(doc)
    assert "## campaign-a" in page and "Commit `abc1234`, 2026-12-19" in page
    assert "| pfcc | 2/4 = 0.500 [" in page and "| 1/4 = 0.250 [" in page
    # recording the same name again replaces it; another name is kept beside it
    doc = record(status, "campaign-b", folder, "def5678", "2026-12-20")
    doc = record(status, "campaign-a", folder, "0000000", "2026-12-21")
    assert list(doc) == ["campaign-a", "campaign-b"] and doc["campaign-a"]["commit"] == "0000000"
    # a superseded record is dropped; dropping one not recorded is one line, nothing changed
    assert list(drop_record(status, "campaign-b")) == ["campaign-a"]
    with pytest.raises(StatusError, match="no record named 'campaign-b'"):
        drop_record(status, "campaign-b")
    assert list(json.loads(status.read_text())) == ["campaign-a"]


def test_a_study_headline_with_its_ladder_is_rendered():
    """The ladder's rates and generated verdict reach the status page as recorded."""
    ladder = {"seed": 1000, "draws": 3, "table_level": None, "verdict": ["PFCC kept it."],
              "rows": [{"level": "L5", "controller": "pfcc", "runs": 3, "kept": 2 / 3,
                        "kept_lo": 0.2, "kept_hi": 0.9, "clean": 0.0, "clean_lo": 0.0,
                        "clean_hi": 0.56, "ceiling": 1.0}]}  # fmt: skip
    page = render({"s": {"commit": "abc", "date": "d", "kind": "study", "command": "c",
                         "rows": [], "ladder": ladder, "wall_s": 531.0}})  # fmt: skip
    # 2/3 = 67 %, the interval as recorded in per cent
    assert "| L5 | pfcc | 3 | 67 % [20 %-90 %] | 0 % [0 %-56 %] | 100 % |" in page
    assert "* PFCC kept it." in page
    assert "Wall time of the study: 8.8 min." in page  # 531 s / 60


def test_docs_record_refuses_bad_input_in_one_line(tmp_path):
    out = tmp_path / "docs"
    r = CliRunner().invoke(app, ["docs", "--out", str(out), "--record", "nodir"])
    assert r.exit_code == 2 and "--record: expected NAME=DIR" in r.output
    r = CliRunner().invoke(app, ["docs", "--out", str(out), "--record", f"x={tmp_path}"])
    assert r.exit_code == 2 and f"{tmp_path / HEADLINE}: no headline.json here" in r.output
    assert not (out / "status.json").exists()
