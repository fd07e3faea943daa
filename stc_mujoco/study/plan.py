"""What `stc-mujoco study` runs, which figures it draws, and with what data.

The plan is data: each `study.figure.Figure` names the drawing function (an object of
`outputs.figures`, or of an analysis beyond the paper: `study.analyses`), the results it waits
for and how its data are picked from the results (`study.results.StudyResults`, filled by the
scheduler `study.run` one job at a time). Nothing here simulates or writes.
"""

from __future__ import annotations

import math

from stc_mujoco.analysis import paper_values as pv
from stc_mujoco.analysis.verdicts.lookup import premise_text
from stc_mujoco.config import Study
from stc_mujoco.control import controllers, registry
from stc_mujoco.outputs import figures, panels
from stc_mujoco.study import analyses
from stc_mujoco.study.figure import Figure, FigurePlan
from stc_mujoco.study.results import StudyResults, SweepSetup

VALIDATE_SAMPLES = 2000  # random states per parameter set of the model check
# Beyond the paper: chattering against the controller's sample time.
CONTROL_PERIODS = (1e-4, 5e-4, 1e-3, 2e-3, 5e-3)  # s
SWEEP_CONTROLLERS = ("smc-sign", "smc-sat", "smc-st", "bst")
SWEEP_HORIZON = 5.0  # s, cap of the sweep's horizon (0.1 ms control at 20 s would be 200k ticks a run)
TABLE2_LAWS = tuple(pv.TABLE4_LAWS.values())  # the controllers of Table 2's switching laws
HEADLINE = ("fl", "smc-st", "bst")


# --- the control-period sweep ----------------------------------------------------------------


def sweep_setup(study: Study) -> SweepSetup:
    """Controllers, horizon and physics steps of the control-period sweep for `study`."""
    have = [n for n in SWEEP_CONTROLLERS if n in study.controllers]
    missing = tuple(n for n in SWEEP_CONTROLLERS if n not in study.controllers)
    big = max(CONTROL_PERIODS)
    horizon = math.floor(min(study.horizon, SWEEP_HORIZON) / big + 1e-9) * big
    physics = []
    for c in CONTROL_PERIODS:
        ratio = c / study.physics_dt
        physics.append(study.physics_dt if study.physics_dt <= c and abs(ratio - round(ratio)) < 1e-9 else c)
    return SweepSetup(
        tuple(have),
        missing,
        CONTROL_PERIODS,
        round(horizon, 12),
        tuple(physics),
        steady_window=round(horizon / 2, 12),
        horizon_cap=SWEEP_HORIZON,
    )


def sweep_study(study: Study, setup: SweepSetup, i: int) -> Study:
    """The study at control period `setup.periods[i]`, the sweep's horizon and steady window."""
    doc = study.model_dump()
    doc.update(horizon=setup.horizon, control_dt=setup.periods[i], physics_dt=setup.physics_dt[i])
    doc["metrics"] = {**doc["metrics"], "steady_window": setup.steady_window}
    return Study.model_validate(doc, context={"roots": study.roots})  # its own controllers where they were found


def sweep_periods(setup: SweepSetup) -> list[int]:
    """Indices of the control periods the sweep runs (none when it has no controller or horizon)."""
    return list(range(len(setup.periods))) if setup.horizon > 0 and setup.controllers else []


# --- figures ---------------------------------------------------------------------------------


def _traces(res: StudyResults, names) -> dict:
    return {n: res.mujoco[n].trace for n in names if n in res.mujoco}


def _metric(res: StudyResults, name: str, key: str):
    return res.mujoco[name].metrics[key]


def _fraction(res: StudyResults) -> float:
    return res.study.metrics.band_fraction


def _sweep_data(res: StudyResults) -> dict:
    s = res.sweep_setup
    return {
        "periods": s.periods,
        "horizon": s.horizon,
        "steady_window": s.steady_window,
        "metrics": {n: [res.sweep.get((n, c)) for c in s.periods] for n in s.controllers},
    }


def _surfaces(names):
    def data(res: StudyResults) -> dict:
        return {
            "traces": _traces(res, names),
            "s_tol": res.study.metrics.s_tol,
            "sliding_times": {n: _metric(res, n, "sliding_time") for n in names},
        }

    return data


PAPER_FIGURES = (
    Figure(
        "fig02_phase_portrait.png",
        "Fig. 2: open-loop phase portrait, MuJoCo against the analytical level sets",
        figures.phase_portrait,
        lambda r: {
            "starts": r.orbits.starts,
            "theta": r.orbits.theta,
            "theta_dot": r.orbits.theta_dot,
            "level_sets": r.orbits.level_sets,
        },
        waits=lambda r: (("orbits",),),
    ),
    Figure(
        "fig03_fl_states_control.png",
        "Fig. 3: feedback linearization, x1 and x2 against the reference, and u",
        figures.fl_states,
        lambda r: {"trace": r.mujoco["fl"].trace},
        ("fl",),
    ),
    Figure(
        "fig04_fl_error_x1.png",
        "Fig. 4: feedback linearization, tracking error of x1",
        figures.fl_error_x1,
        lambda r: {
            "trace": r.mujoco["fl"].trace,
            "band": r.study.reach_band,
            "band_fraction": r.study.metrics.band_fraction,
            "reach_time": _metric(r, "fl", "reach_time"),
        },
        ("fl",),
    ),
    Figure(
        "fig05_fl_errors_x1_x2.png",
        "Fig. 5: feedback linearization, tracking errors of x1 and x2",
        figures.fl_errors,
        lambda r: {"trace": r.mujoco["fl"].trace},
        ("fl",),
    ),
    Figure(
        "table3_laws.png",
        "Table 3: u(t) and |s(t)| of every Table 2 law",
        figures.laws_grid,
        lambda r: {"traces": _traces(r, TABLE2_LAWS), "s_tol": r.study.metrics.s_tol},
        TABLE2_LAWS,
    ),
    Figure(
        "fig06_laws_x1_tracking.png",
        "Fig. 6: x1 tracking under the Table 2 laws",
        figures.laws_x1,
        lambda r: {"traces": _traces(r, TABLE2_LAWS), "band": r.study.reach_band, "band_fraction": _fraction(r)},
        TABLE2_LAWS,
    ),
    Figure(
        "fig07_laws_x2_tracking.png",
        "Fig. 7: x2 tracking under the Table 2 laws, with a zoom on sign(s)'s chattering",
        figures.laws_x2,
        lambda r: {"traces": _traces(r, TABLE2_LAWS)},
        TABLE2_LAWS,
    ),
    Figure(
        "fig08_bst_control.png",
        "Fig. 8: backstepping super-twisting, u(t)",
        figures.bst_control,
        lambda r: {"trace": r.mujoco["bst"].trace},
        ("bst",),
    ),
    Figure(
        "fig09_bst_sliding_surface.png",
        "Fig. 9: backstepping super-twisting, |s(t)|",
        figures.bst_surface,
        _surfaces(("bst",)),
        ("bst",),
    ),
    Figure(
        "fig10_tracking_comparison.png",
        "Fig. 10: x1 of FL, super-twisting SMC and backstepping super-twisting",
        figures.tracking_comparison,
        lambda r: {"traces": _traces(r, HEADLINE)},
        HEADLINE,
    ),
    Figure(
        "fig11_phase_plane_comparison.png",
        "Fig. 11: the same in the (x1, x2) plane",
        figures.phase_plane_comparison,
        lambda r: {"traces": _traces(r, HEADLINE)},
        HEADLINE,
    ),
    Figure(
        "fig12_tracking_errors.png",
        "Fig. 12: the same, tracking errors",
        figures.error_comparison,
        lambda r: {"traces": _traces(r, HEADLINE), "band": r.study.reach_band, "band_fraction": _fraction(r)},
        HEADLINE,
    ),
    Figure(
        "fig13_sliding_surfaces.png",
        "Fig. 13: |s(t)| of super-twisting SMC and backstepping super-twisting",
        figures.surfaces_comparison,
        _surfaces(("smc-st", "bst")),
        ("smc-st", "bst"),
    ),
    Figure(
        "beyond_chattering_vs_control_period.png",
        "Beyond the paper: chattering and tracking against the control period",
        figures.control_period_sweep,
        _sweep_data,
        waits=lambda r: tuple(("sweep", r.sweep_setup.periods[i]) for i in sweep_periods(r.sweep_setup)),
    ),
    Figure(
        "beyond_cart_travel.png",
        "Beyond the paper: cart travel of every controller",
        figures.cart_travel,
        lambda r: {"traces": _traces(r, r.names)},
        waits=lambda r: tuple(("mujoco", n) for n in r.names),
    ),
)
FIGURES = PAPER_FIGURES + tuple(a.figure for a in analyses.REGISTRY.values() if a.figure is not None)


def _with_surface(res: StudyResults) -> tuple[str, ...]:
    """The controllers that ran with a sliding variable of their own (an `s` that is not NaN)."""
    return tuple(
        n
        for n in res.names
        if n in res.mujoco and "s" in res.mujoco[n].trace and not math.isnan(res.mujoco[n].trace["s"][0])
    )


def _every(res: StudyResults) -> tuple:
    return tuple(("mujoco", n) for n in res.names)


# The figures of whatever controllers ran, for a study whose controllers are not the paper's eleven
# (figures 3-13 show the paper's, and are skipped where those did not run; the paper's own study runs the
# baselines too, which only these show): drawn only there.
STUDY_FIGURES = (
    Figure(
        "controllers_tracking.png",
        "x1 of every controller of the study against the reference",
        figures.tracking_comparison,
        lambda r: {"traces": _traces(r, r.names)},
        waits=_every,
    ),
    Figure(
        "controllers_errors.png",
        "tracking error e1 of every controller of the study",
        figures.error_comparison,
        lambda r: {"traces": _traces(r, r.names), "band": r.study.reach_band, "band_fraction": _fraction(r)},
        waits=_every,
    ),
    Figure(
        "controllers_control.png",
        "u(t) of every controller of the study",
        panels.control_comparison,
        lambda r: {"traces": _traces(r, r.names), "peaks": {n: _metric(r, n, "u_max") for n in r.names}},
        waits=_every,
    ),
    Figure(
        "controllers_sliding.png",
        "|s(t)| of every controller of the study with a sliding variable",
        panels.surfaces_comparison,
        lambda r: _surfaces(_with_surface(r))(r),
        waits=_every,
    ),
)


def _has_surface(study: Study, name: str) -> bool:
    return controllers.of_study(name, study).has_surface


def _paper_title(title: str, study: Study) -> str:
    """A paper figure's title on a study whose premises differ: not the paper's Fig. N, but the same plot."""
    head, sep, rest = title.partition(": ")
    if not sep or not head.startswith(("Fig. ", "Table ")) or not premise_text(study):
        return title
    return f"{rest} (as the paper's {head}, on this study's settings)"


def plan_figures(study: Study, setup: SweepSetup, beyond_setup: analyses.Setup | None = None) -> list[FigurePlan]:
    """Which figures are drawn; a figure that needs a controller the study does not run is skipped, and so
    is one of an analysis beyond the paper that does not run (none of its laws in the study, or no horizon)."""
    plans = []
    # not the paper's eleven (a part of them, the baselines, a user's law): the paper's figures do not show
    # every controller that ran, these do
    own = set(study.controllers) != set(registry.GROUPS[registry.ALL])
    for fig in FIGURES + (STUDY_FIGURES if own else ()):
        if fig.analysis is not None:
            if not analyses.asked(analyses.REGISTRY[fig.analysis], beyond_setup):
                continue  # an optional analysis the study does not ask for: no row at all
            if beyond_setup is None or not beyond_setup.runs(fig.analysis):
                plans.append(
                    FigurePlan(
                        fig, False, f"skipped: {analyses.REGISTRY[fig.analysis].who} not in the study, or no horizon"
                    )
                )
                continue
        if fig.filename == "controllers_sliding.png" and not any(_has_surface(study, n) for n in study.controllers):
            plans.append(FigurePlan(fig, False, "skipped: no controller of the study has a sliding variable"))
            continue
        missing = [n for n in fig.needs if n not in study.controllers]
        if fig.draw is figures.control_period_sweep:
            if setup.horizon <= 0:
                note = (
                    f"skipped: the study horizon is shorter than one {max(CONTROL_PERIODS) * 1e3:g} ms control period"
                )
                plans.append(FigurePlan(fig, False, note))
                continue
            if not setup.controllers:
                missing = list(SWEEP_CONTROLLERS)
        note = f"skipped: needs {', '.join(missing)}, not in the study's controllers" if missing else ""
        plans.append(FigurePlan(fig, not missing, note, _paper_title(fig.title, study)))
    return plans
