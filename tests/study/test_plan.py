"""Which figures a study draws: the paper's where their controllers ran, and those of whatever ran."""

from helpers import PAPER, ROOT

from stc_mujoco.resolve import load_study
from stc_mujoco.study import plan

OWN = ROOT / "examples" / "own_controllers.yaml"
CONTROLLERS = (
    "controllers_tracking.png",
    "controllers_errors.png",
    "controllers_control.png",
    "controllers_sliding.png",
)


def _plans(study) -> dict:
    return {p.filename: p for p in plan.plan_figures(study, plan.sweep_setup(study))}


def test_a_study_of_other_controllers_draws_what_ran():
    """bst and one's own laws: no Fig. 10 (it needs fl and smc-st), but x1, e1, u and |s| of the three."""
    plans = _plans(load_study(OWN))
    assert not plans["fig10_tracking_comparison.png"].drawn
    assert all(plans[f].drawn for f in CONTROLLERS)
    # its premises differ (a 10 s horizon): a paper figure it draws is titled as what it is
    assert plans["fig08_bst_control.png"].title == (
        "backstepping super-twisting, u(t) (as the paper's Fig. 8, on this study's settings)"
    )
    # no controller with a sliding variable: no |s| figure of them
    none = _plans(load_study(OWN, ["controllers=[fl, mylab.laws:pd_ff]", "gains.custom={}"]))
    assert none["controllers_tracking.png"].drawn and not none["controllers_sliding.png"].drawn


def test_the_study_figures_show_what_no_paper_figure_does():
    """The paper's figures show the paper's eleven controllers; the paper's study also runs the linear
    baselines, which only the study's own figures show. A study of exactly the eleven draws none of them."""
    plans = _plans(load_study(PAPER))
    assert all(plans[f].drawn for f in CONTROLLERS)
    assert plans["fig10_tracking_comparison.png"].title.startswith("Fig. 10: ")
    eleven = _plans(load_study(PAPER, ["controllers=[all]"]))
    assert not any(f in eleven for f in CONTROLLERS)
    short = _plans(load_study(PAPER, ["horizon=5"]))  # another experiment: not the paper's Fig. 10
    assert short["fig10_tracking_comparison.png"].title.endswith("(as the paper's Fig. 10, on this study's settings)")


def test_a_study_other_than_the_papers_writes_beside_it_by_default():
    """Without --out the paper's study writes out/study and any other out/studies/<name> (a name made one
    folder), so `stc-mujoco study studies/bench.yaml` never replaces the paper's outputs."""
    from pathlib import Path

    from stc_mujoco.resolve import load_study
    from stc_mujoco.study.run import default_out

    assert default_out(load_study("paper")) == Path("out/study")
    assert default_out(load_study("bench")) == Path("out/studies/bench")
    assert default_out(load_study("paper", ["name=../../etc x"])) == Path("out/studies/etc-x")


def test_every_batch_of_the_analyses_runs_on_the_engine_the_study_was_given(tmp_path):
    """`study --engine numpy` reaches every analysis' batch (not only the paper's runs): each job of
    `plan_jobs` carries the engine, and a batch run that way names the engine that ran it."""
    import functools

    from stc_mujoco.resolve import load_study
    from stc_mujoco.study import analyses
    from stc_mujoco.study.analyses.common import run_batch, run_of
    from stc_mujoco.study.plan import plan_figures, sweep_setup
    from stc_mujoco.study.results import StudyResults
    from stc_mujoco.study.run import plan_jobs

    study = load_study("paper", ["horizon=0.2"])
    res = StudyResults(study, "paper", ())
    res.sweep_setup = sweep_setup(study)
    res.beyond_setup = analyses.setup(study)
    res.figures = plan_figures(study, res.sweep_setup, res.beyond_setup)
    batches = {b.key for b in res.beyond_setup.batches}
    jobs = [j for j in plan_jobs(res, tmp_path, "numpy") if j.key in batches]
    assert jobs and len(jobs) == len(batches)
    for job in jobs:
        assert isinstance(job.fn, functools.partial) and job.fn.keywords == {"engine": "numpy"}, job.label
    from stc_mujoco.control import controllers

    runs = [run_of(study, study.plant, study.initial, study.perturbation, False)]
    (result,) = run_batch(study, [controllers.of_study("bst", study)], runs, engine="numpy")
    assert result.engine.value == "numpy"


def test_an_analysis_records_are_in_the_plans_order_whichever_batch_finishes_first():
    """Batches finish in any order on two workers; the merged records (and so the CSVs and the report)
    follow the plan's order of batches: the same bytes from run to run."""
    from stc_mujoco.study.analyses.common import merge

    order = [("beyond", "effort", 1), ("beyond", "effort", 2), ("beyond", "lag", 1)]
    records = {order[0]: ("a", "b"), order[1]: ("c",), order[2]: ("x",)}
    seen = []
    for arrival in (order, order[::-1], [order[1], order[2], order[0]]):
        beyond, parts = {}, {}
        for key in arrival:
            merge(beyond, key, records[key], parts=parts, order=order)
        seen.append(beyond)
    assert seen[0] == seen[1] == seen[2] == {"effort": ("a", "b", "c"), "lag": ("x",)}
