"""``hfvlab tune``: the score, the gain spaces, a study end to end, kill and resume."""

import math
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hfvlab.cli import app
from hfvlab.control.registry import get_controller
from hfvlab.scenarios.load import load_scenario
from hfvlab.scenarios.schema import Acceptance, Tune
from hfvlab.tune import TuneError, TuneSpec, run_score, run_tuning
from hfvlab.tune.space import SpaceError, as_gains, load_space, read_space_file, start_point
from hfvlab.tune.tuner import training_seeds

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper.toml"
USER = ROOT / "examples" / "custom_controller.py"
SHORT = ["duration=20"]  # the 20-s variant of the paper scenario (issue's must-show)


def _row(**kw):
    base = dict(status="ok", event_time=math.nan, t_end=300.0, iae_V=30.0, iae_h=30.0,
                maca_delta_e_dot=1.0, maca_Phi_dot=0.02, stop_share=0.0, clean=True,
                start_move_delta_e=0.0, start_move_Phi=0.0)  # fmt: skip
    base.update(kw)
    return base


def test_score_ranks_slamming_below_smooth_and_early_ends_below_both():
    """From the formula of hfvlab.tune.score: both runs keep their envelopes for 300 s with
    the same tracking; the slamming one has the paper-scenario PFCC's activity (stop share
    0.17, MACA 55 deg/s and 2 1/s), which adds w_a (b(11) + b(20) + b(17)) - w_a (b(0.2) +
    b(0.2) + b(0)) = 2.56 to its score. A run ending at 150 s adds w_s / 2 = 5."""
    tune, acc = Tune(), Acceptance()
    smooth = run_score(_row(), 300.0, tune, acc)
    slam = run_score(_row(maca_delta_e_dot=55.0, maca_Phi_dot=2.0, stop_share=0.17, clean=False),
                     300.0, tune, acc)  # fmt: skip
    b = lambda x: x / (1 + x)
    assert slam - smooth == pytest.approx(b(11) + b(20) + b(17) - 2 * b(0.2), rel=1e-12)
    early = run_score(_row(status="left_envelope", event_time=150.0, t_end=150.0, iae_V=15.0,
                           iae_h=15.0, clean=False), 300.0, tune, acc)  # fmt: skip
    assert early - smooth == pytest.approx(5.0, rel=1e-12)
    assert smooth < slam < early
    # a metric that could not be measured (a run of two samples) counts in full, never as 0
    nan_act = run_score(_row(maca_delta_e_dot=math.nan), 300.0, tune, acc)
    assert nan_act - smooth == pytest.approx(1.0 - b(0.2), rel=1e-12)
    # a start within the bumpless bound (5 deg) adds nothing; one of 15 deg, twice the bound
    # beyond it, adds w_0 b(2) = 2 * 2/3; a start that cannot be judged (the run ended within
    # the window: nan) counts in full, w_0 per term
    assert run_score(_row(start_move_delta_e=5.0), 300.0, tune, acc) == smooth
    bump = run_score(_row(start_move_delta_e=15.0), 300.0, tune, acc)
    assert bump - smooth == pytest.approx(2.0 * 2.0 / 3.0, rel=1e-12)
    unjudged = run_score(_row(start_move_delta_e=math.nan, start_move_Phi=math.nan), 300.0,
                         tune, acc)  # fmt: skip
    assert unjudged - smooth == pytest.approx(4.0, rel=1e-12)
    # the start weighs less than the flight: the worst start (4) costs less than losing the
    # last half of the flight (w_s / 2 = 5)
    assert unjudged < early


def test_every_builtin_declares_a_space_that_holds_its_own_gains(tmp_path):
    for name in ("pfcc", "cicc", "ciuc", "lqdob", "lqr"):
        ctrl = get_controller(name)
        d = ctrl.resolve_params({})
        space = load_space(ctrl, d, None)
        x0 = start_point(space, d)
        for k, r in space.items():
            assert r.low <= x0[k] <= r.high, (name, k)
        # the start point rejoins into the controller's own gains, lists included
        g = as_gains(x0, d)
        for k, v in g.items():
            assert v == pytest.approx(d[k]), (name, k)


def test_space_file_errors_name_the_file_and_the_gain(tmp_path):
    ctrl = get_controller("pfcc")
    d = ctrl.resolve_params({})
    bad = tmp_path / "s.toml"
    bad.write_text("[space]\nkappa_V9 = { low = 1, high = 2 }\n")
    with pytest.raises(SpaceError, match=r"s\.toml: kappa_V9: .*no gain"):
        load_space(ctrl, d, str(bad))
    bad.write_text("[space]\nkappa_V1 = { low = 2, high = 1 }\n")
    with pytest.raises(SpaceError, match=r"space\.kappa_V1: .*inverted"):
        read_space_file(str(bad))
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SpaceError, match="cannot be read as text"):
        read_space_file(str(bad))
    bad.write_text("[space]\n'observer_omega.7' = { low = 1, high = 2 }\n")
    with pytest.raises(SpaceError, match="has no element 7"):
        load_space(ctrl, d, str(bad))
    with pytest.raises(TuneError, match="--heldout-seed"):
        TuneSpec("pfcc", 8, 2, seed=3, heldout_seed=3)


class Killed(Exception):
    pass


def _spec():
    return TuneSpec("pfcc", trials=8, draws=2, seed=0, generation=4, batch=2, heldout=2)


def test_tune_ends_writes_its_files_and_a_killed_study_resumes_to_the_same_trials(tmp_path):
    """8 trials x 2 draws on the 20-s variant: two generations of 4 trials, each four vmap
    batches of 2 runs. The killed study stops after the second generation's runs have flown
    and before its trials are told, as a kill during a generation leaves it."""
    sc = load_scenario(PAPER, SHORT)
    full = run_tuning(tmp_path / "full", sc, _spec())
    for f in ("gains.toml", "trials.csv", "report.md", "convergence.png", "study.db",
              "heldout.csv", "training.csv", "tune.json"):  # fmt: skip
        assert (tmp_path / "full" / f).is_file(), f
    assert len(full.trials) == 8
    # trial 0 flies the controller's own gains: those of the scenario's [gains.pfcc]
    pfcc = get_controller("pfcc")
    own = start_point(pfcc.tuning_space(), pfcc.resolve_params(sc.params_for("pfcc")))
    assert {k: full.trials[0][k] for k in own} == pytest.approx(own)
    assert full.best_score == min(t["score"] for t in full.trials)
    text = (tmp_path / "full" / "gains.toml").read_text()
    assert text.startswith("# hfvlab tune ")
    assert tomllib.loads(text)["gains"]["pfcc"] == full.gains
    assert "held-out" in (tmp_path / "full" / "report.md").read_text()

    def kill(done, total):
        if done >= 16:
            raise Killed

    with pytest.raises(Killed):
        run_tuning(tmp_path / "cut", sc, _spec(), on_progress=kill)
    assert len((tmp_path / "cut" / "trials.csv").read_text().splitlines()) == 1 + 4
    with pytest.raises(TuneError, match="holds a tuning run already"):
        run_tuning(tmp_path / "cut", sc, _spec())
    resumed = run_tuning(tmp_path / "cut", sc, _spec(), resume=True)
    assert (tmp_path / "cut" / "trials.csv").read_text() == (
        tmp_path / "full" / "trials.csv"
    ).read_text()
    assert resumed.gains == full.gains
    # held-out draws are no training draws
    assert not set(training_seeds(_spec())) & set(
        training_seeds(TuneSpec("pfcc", 8, 2, seed=_spec().heldout_seed))
    )


def test_tune_a_user_controller_file_from_the_command_line(tmp_path):
    out = tmp_path / "smc"
    res = CliRunner().invoke(app, [
        "tune", str(PAPER), "--controller", f"{USER}:SlidingMode", "--trials", "4",
        "--draws", "1", "--heldout", "1", "--generation", "2", "--batch", "2",
        "--out", str(out), "--set", "duration=20",
    ])  # fmt: skip
    assert res.exit_code == 0, res.output
    gains = tomllib.loads((out / "gains.toml").read_text())["gains"]["smc"]
    assert set(gains) == {"lambda", "rho_Phi", "rho_delta_e_deg_s", "phi_Phi", "phi_delta_e_deg"}
    assert len((out / "trials.csv").read_text().splitlines()) == 1 + 4
    # bad input: one line, exit code 2, nothing written
    bad = CliRunner().invoke(app, ["tune", str(PAPER), "--trials", "0", "--out",
                                   str(tmp_path / "none")])  # fmt: skip
    assert bad.exit_code == 2 and "--trials" in bad.output
    assert not (tmp_path / "none").exists()


def test_from_defaults_drops_only_the_tuned_controllers_gains():
    """``hfvlab tune --from-defaults`` (tune.tuner.without_gains): the search starts at the
    controller's code defaults, whatever the scenario's [gains.NAME] says; the tables of the
    other controllers stay as they are (scenarios/paper.toml holds all four)."""
    from hfvlab.control.registry import get_controller
    from hfvlab.scenarios.load import load_scenario
    from hfvlab.tune.tuner import without_gains

    sc = load_scenario("scenarios/paper.toml")
    assert {"pfcc", "cicc", "ciuc", "lqdob"} <= set(sc.gains)
    out = without_gains(sc, "cicc")
    assert "cicc" not in out.gains
    assert {k: out.gains[k] for k in ("pfcc", "ciuc", "lqdob")} == {
        k: sc.gains[k] for k in ("pfcc", "ciuc", "lqdob")
    }
    ctrl = get_controller("cicc")
    assert ctrl.resolve_params(out.params_for("cicc", "cicc")) == ctrl.resolve_params({})
    picked = sc.model_copy(update={"controller": sc.controller.model_copy(
        update={"name": "cicc", "params": {"k_V": 1.0}})})  # fmt: skip
    assert without_gains(picked, "cicc").controller.params == {}
