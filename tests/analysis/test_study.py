"""The study's parts: the exogenous disturbances it plots and the ordering it reports. The study
itself, every file and tables that agree with the runs, is checked through the example that
runs it (tests/examples/test_examples.py::test_reproduce_paper)."""

import numpy as np
import xarray as xr

from hfvlab.scenarios.load import load_scenario


def _study_run(label, t_end, z=1.0, status="left_envelope", **indices):
    """A StudyRun of the paper case whose z_V = z_h = z (constant) over [0, 1] s, with the
    row's status, event time, end of metrics and any Table 3 indices."""
    from hfvlab.analysis.study import StudyRun

    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    ds = xr.Dataset({"z_V": ("t", np.full_like(t, z)), "z_h": ("t", np.full_like(t, z))},
                    coords={"t": t})  # fmt: skip
    row = {"status": status, "event_time": t_end, "t_end": t_end, **indices}
    return StudyRun("paper", label, ds, row)


def test_exogenous_disturbances_are_those_the_engine_applies():
    # (17) integrated alone with the run's noise equals what the closed loop recorded (the
    # Gauss-Markov states do not depend on the plant); independent of the controller
    from hfvlab.analysis.study import exogenous_disturbances
    from hfvlab.scenarios.build import build
    from hfvlab.sim.engine import simulate

    sc = load_scenario("scenarios/paper.toml", ["duration=5.0", "uncertainty.sample=false",
                                                "disturbances.sinusoid.t_start=1.0"])  # fmt: skip
    b = build(sc, "lqr")
    recs, _ = simulate(b.controller, b.config, b.setup)
    d = np.asarray(recs["dist"])
    assert np.abs(d).max() > 0.1  # the sinusoids are on
    assert np.abs(exogenous_disturbances(b) - d).max() < 1e-12


def test_ordering_over_a_common_span_needs_an_iae():
    """Runs that end before two logged points have no IAE over the common span: the report
    states no ordering there; with a longer common span it orders by the IAE, which for
    z = a (a constant) over [0, T] is |a| T (independent computation)."""
    from hfvlab.analysis.study import ordering

    run = _study_run
    short = [run("pfcc", 0.25, 1.0), run("cicc", 0.0, 2.0), run("ciuc", 0.0, 3.0)]
    lines = ordering(short, "paper")
    assert sum("no ordering" in s for s in lines) == 2
    assert not any(" < " in s for s in lines)
    longer = [run("pfcc", 0.5, 3.0), run("cicc", 0.5, 1.0), run("ciuc", 1.0, 2.0)]
    lines = ordering(longer, "paper")
    # IAE over [0, 0.5]: 1.5, 0.5, 1.0 ft s -> cicc < ciuc < pfcc
    assert any("IAE of V: cicc < ciuc < pfcc" in s for s in lines)


def test_those_that_flew_the_whole_scenario_are_ordered_over_it():
    """With one controller out early, the two that flew the whole scenario are still ordered
    by the Table 3 indices over the whole run (the rows' own values), with whether PFCC is
    the lowest among them; a controller out early takes no part in that ordering."""
    from hfvlab.analysis.study import as_bullets, ordering

    def run(label, status, t_end, iae_V, iae_h):
        return _study_run(label, t_end, status=status, iae_V=iae_V, rmse_V=iae_V,
                          iae_h=iae_h, rmse_h=iae_h)  # fmt: skip

    runs = [run("pfcc", "ok", 1.0, 2.0, 1.0), run("cicc", "left_envelope", 0.5, 0.1, 0.1),
            run("ciuc", "ok", 1.0, 1.0, 3.0)]  # fmt: skip
    lines = ordering(runs, "paper")
    assert any("among those that flew it (pfcc, ciuc)" in s for s in lines)
    nested = [s.strip() for s in lines if s.startswith("  ")]
    assert nested == ["iae_V: ciuc < pfcc — PFCC lowest: no",
                      "rmse_V: ciuc < pfcc — PFCC lowest: no",
                      "iae_h: pfcc < ciuc — PFCC lowest: yes",
                      "rmse_h: pfcc < ciuc — PFCC lowest: yes"]  # fmt: skip
    md = as_bullets(lines)
    assert all(m.startswith("  * ") for m in md if "lowest" in m)
    # only one flew the whole scenario: nothing to order over it
    runs[2] = run("ciuc", "left_envelope", 0.7, 1.0, 3.0)
    assert not any("among those" in s for s in ordering(runs, "paper"))


def test_the_report_says_from_the_run_why_a_baseline_ended_early():
    from hfvlab.analysis.study import baseline_note

    def run(label, status, **m):
        r = _study_run(label, 0.349, status=status, **m)
        r.row["event_state"] = "Q"
        return r

    both = [run("pfcc", "ok"), run("cicc", "left_envelope", stop_share=0.25,
                                    start_move_delta_e=24.5, start_move_Phi=0.31),
            run("ciuc", "constraint_violated")]  # fmt: skip
    assert baseline_note(both, "paper") == [
        "cicc ends at 0.349 s (Q envelope): an actuator at a stop 25 % of that time; δe moved "
        "24.5 deg and Φ 0.31 in the first 0.1 s.",
        "ciuc ends at 0.349 s (Q envelope)."]  # fmt: skip
    assert baseline_note([run("pfcc", "left_envelope"), run("cicc", "ok"), run("ciuc", "ok")],
                         "paper") == []  # fmt: skip
    assert baseline_note(both, "quiet") == []  # no runs of that case
    # Phi at the band's full rate over the whole span (MACA of Phi_dot = the rate)
    slammed = [run("pfcc", "ok"), run("cicc", "left_envelope", maca_Phi_dot=0.5)]
    assert baseline_note(slammed, "paper", band_Phi=0.5) == [
        "cicc ends at 0.349 s (Q envelope): Φ moved at the engagement band's full rate "
        "(0.5 1/s) all that time: its law asked for more than the band passes."]  # fmt: skip
    assert baseline_note(slammed, "paper", band_Phi=0.0) == [
        "cicc ends at 0.349 s (Q envelope)."]  # fmt: skip


def test_the_report_describes_the_scenario_it_ran():
    # the paragraph of choices reads duration, prefilter, noise convention, sinusoids and
    # uncertainty from the scenario: the values of scenarios/paper.toml, then changed ones
    from hfvlab.analysis.study import choices_line

    paper = load_scenario("scenarios/paper.toml")
    line = choices_line(paper)
    for text in ("duration 300 s", "ω = 0.04 rad/s;", "held over 1 ms",
                 "deg/s, deg/s, deg/s²", "sinusoids on V̇ and ḣ from 200 s",
                 "±30 % uncertainty drawn"):  # fmt: skip
        assert text in line, text
    other = paper.model_copy(deep=True)
    other.duration = 120.0
    other.reference.omega_h = 0.1
    other.disturbances.gauss_markov.noise_period = 0.01
    other.disturbances.gauss_markov.scale = {"gamma": 1.0, "alpha": 1.0, "Q": 1.0}
    other.disturbances.sinusoid.enabled = False
    other.uncertainty.sample = False
    line = choices_line(other)
    for text in ("duration 120 s", "ω = 0.04 rad/s (V), 0.1 rad/s (h)",
                 "held over 10 ms", "rad/s, rad/s, rad/s²", "the sinusoids off",
                 "no aerodynamic uncertainty"):  # fmt: skip
        assert text in line, text
    assert "300 s" not in line and "1 ms" not in line
    other.disturbances.gauss_markov.enabled = False
    assert "Gauss-Markov noise (17) off" in choices_line(other)
    other.uncertainty.sigma_all = -0.15
    assert "every aerodynamic coefficient scaled alike, σ = -15 %" in choices_line(other)
    other.uncertainty.sigma = {"CM_de": 0.1}
    assert "σ = -15 %, 1 of them at their own fixed factors" in choices_line(other)


def test_the_report_names_the_scenarios_own_actuator_reading():
    # the paragraph of choices follows [actuators], not a fixed text
    from hfvlab.analysis.study import choices_line
    from hfvlab.scenarios.schema import Scenario

    pos = choices_line(Scenario.model_validate({}))
    act = {"limits": "commands", "zeta_e1": 0.4, "zeta_e2": 0.6}
    cmd = choices_line(Scenario.model_validate({"actuators": act}))
    assert "limits on the positions Φ, δe only" in pos and "ζ_e1 = 0.5, ζ_e2 = 0.5" in pos
    assert "on each command before the fault acts" in cmd and "ζ_e1 = 0.4, ζ_e2 = 0.6" in cmd


def test_fig5_marks_the_indices_a_short_run_does_not_define():
    # a baseline out within a logged step has NaN indices: Fig. 5 writes "n/a" at exactly
    # those bars (positions in the order of the controllers)
    from hfvlab.analysis.study_plots import missing_bars

    assert missing_bars([56.8, float("nan"), float("nan")]) == [1, 2]
    assert missing_bars([1.0, 0.0, 2.5]) == []


def test_a_status_line_reports_the_clean_flag_and_its_figures():
    """A report's bullet carries the clean flag; a run too short for the figures says so
    instead of printing "n/a %" (values made up here)."""
    import math as m

    from hfvlab.analysis.study import status_line

    margins = {f"margin_{x}": 0.1 for x in ("V", "h", "gamma", "alpha", "Q")}
    short = dict(
        status="left_envelope",
        event_state="Q",
        event_time=0.02,
        clean=False,
        stop_share=m.nan,
        maca_delta_e_dot=m.nan,
        maca_Phi_dot=m.nan,
        **margins,
    )
    assert "clean: no (the run ended within its first samples)" in status_line("cicc", short)
    full = dict(short, status="ok", event_time=m.inf, stop_share=0.174,
                maca_delta_e_dot=55.24, maca_Phi_dot=2.018)  # fmt: skip
    line = status_line("pfcc", full)
    assert "clean: no (at a stop 17.4 % of the time, MACA δ̇e 55.24 deg/s, Φ̇ 2.018 1/s)" in line
