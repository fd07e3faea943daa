"""Equal effort: is backstepping's c2 s just more gain, and what is it for? (report 6.5)

Symmetric: smc-st over an alpha x omega grid, bst over the same grid times c2 (with c2 = 0 the two
compute the same force: docs/method.md, erratum 6), every gain point from a set of initial states.
Beside them the linear baselines (docs/method.md 4.5), each over the one knob that sweeps its effort
monotonically with the rest of its design held: `lqr` over R = r (Q held at the study's: cheap to
expensive control, every gain of K falling as r grows, so the force from any start falls with it),
`linear` over its reaching pole k/phi at the study's lambda (the force it asks for is (k/phi) |s| / b,
proportional to the pole from any start, where the surface slope lambda would change what it tracks
too). bst's front is compared with each baseline's as with smc-st's.
Effort is read over the set, not from one kick at t = 0: the largest peak |u| over the starts, and
the RMS of u - u_ff (the force beyond the ideal feedforward) averaged over them; performance is the
median over the starts of the reach time, the sliding time and the MSE, with their spread. c2's
benefit is 1 - (bst's front)/(smc-st's front) at equal effort, with a bootstrap interval over the
starts. Beside it: the force at t = 0 and after the reaching phase (the paper's "less surge"), and
bst over c2 on mass-and-length-mismatched plants against the generalized super-twisting's bound on
its linear term (`analysis.backstepping.linear_term_bound`).

`GRID` is what the study runs; `FULL` the full grids, run by `make effort` (tools/effort_grid.py).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from stc_mujoco.analysis import criteria
from stc_mujoco.analysis.findings import Findings, Records, quantity
from stc_mujoco.analysis.fronts import BASELINES, EFFORTS, OBJECTIVES, Point, Table, benefits, points
from stc_mujoco.analysis.verdicts import effort as rules
from stc_mujoco.config import Study
from stc_mujoco.control import controllers
from stc_mujoco.outputs import beyond_figures
from stc_mujoco.physics import analytic
from stc_mujoco.study.analyses.common import (
    Batch,
    Plan,
    capped,
    derive,
    feedforward_force,
    pick,
    run_batch,
    run_of,
)
from stc_mujoco.study.analyses.effort_mismatch import TRACKS, MismatchRun, gains_at, mismatch_task
from stc_mujoco.study.analyses.registry import analysis
from stc_mujoco.study.figure import Figure


@dataclass(frozen=True)
class Grid:
    """What the analysis runs: the gain grid (bst's c2 > 0; smc-st is c2 = 0), the baselines' knobs (lqr's r,
    1/N^2; linear's reaching pole k/phi, 1/s), the initial states (theta0 rad, theta_dot0 rad/s; the study's own
    is added first), the horizon (s), and the mismatched plants (pole mass and half-length as factors of the
    controller's model) with bst's c2 there and that horizon (s)."""

    alphas: tuple[float, ...]
    omegas: tuple[float, ...]
    c2s: tuple[float, ...]
    starts: tuple[tuple[float, float], ...]
    horizon: float
    masses: tuple[float, ...]
    lengths: tuple[float, ...]
    mismatch_c2s: tuple[float, ...]
    mismatch_horizon: float
    plants: tuple[tuple[float, float], ...] | None = None  # (mass, length) pairs; None: every mass x length
    lqr_rs: tuple[float, ...] = ()  # the study's own r is added (`grid_for`)
    linear_poles: tuple[float, ...] = ()  # the study's own k/phi is added


GRID = Grid(
    alphas=(1.0, 2.0, 3.0, 4.0, 8.0),
    omegas=(2.0, 8.0, 32.0),
    c2s=(1.0, 5.0),
    lqr_rs=(0.01, 0.1, 1.0, 10.0, 100.0),
    linear_poles=(2.5, 5.0, 10.0, 20.0, 45.0, 90.0, 180.0),
    starts=((-0.2, -0.5), (-0.2, 0.5), (0.1, -0.5), (0.3, 0.5)),
    horizon=3.0,
    masses=(1.0, 4.0, 16.0),
    lengths=(1.0, 2.52, 4.0),
    mismatch_c2s=(0.0, 2.5, 5.0, 10.0, 25.0),
    mismatch_horizon=10.0,
    plants=((1.0, 2.52), (1.0, 4.0), (4.0, 4.0), (16.0, 1.0), (16.0, 4.0)),
)
FULL = Grid(
    alphas=(1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0, 8.0, 12.0),
    omegas=(2.0, 4.0, 8.0, 16.0, 32.0),
    c2s=(1.0, 2.5, 5.0, 10.0),
    lqr_rs=(0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0),
    linear_poles=(2.5, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 45.0, 90.0, 180.0, 360.0),
    starts=tuple((a, b) for a in (-0.3, -0.1, 0.1, 0.3) for b in (-0.5, 0.5)),
    horizon=3.0,
    masses=tuple(4.0**i for i in (-1, -0.5, 0, 0.5, 1, 1.5, 2)),  # x0.25-x16, as `make sweep`
    lengths=tuple(4.0 ** (i / 3) for i in range(-3, 4)),  # x0.25-x4
    mismatch_c2s=(0.0, 1.0, 2.5, 5.0, 10.0, 20.0, 40.0),
    mismatch_horizon=10.0,
)
SHORT = {
    "reach_time": "reach time",
    "sliding_time": "sliding time",
    "mse": "MSE",
    "peak": "peak |u|",
    "rms": "RMS force",
}


@dataclass(frozen=True)
class EffortRun:
    """One run of the grid: controller and gains (c2 None for smc-st; alpha, omega and c2 None for a baseline,
    whose gain is `lqr_r`, R of lqr in 1/N^2, or `linear_pole`, k/phi of linear in 1/s), start, and what it
    measured: peak |u|, u(0), s(0), the RMS of u - u_ff, max |u - u_ff| after s first changes sign (the surge
    past the kick) and when that is, reach and sliding time, MSE."""

    controller: str
    alpha: float | None
    omega: float | None
    c2: float | None
    theta0: float
    theta_dot0: float
    fell: float | None
    u_max: float | None = None
    u0: float | None = None
    s0: float | None = None
    rms: float | None = None
    surge: float | None = None
    crossing: float | None = None
    reach_time: float | None = None
    sliding_time: float | None = None
    mse: float | None = None
    lqr_r: float | None = None
    linear_pole: float | None = None

    @property
    def knob(self) -> float | None:
        """A baseline's effort knob (lqr's r or linear's k/phi), None for the super-twisting laws."""
        return self.lqr_r if self.lqr_r is not None else self.linear_pole


@dataclass(frozen=True, kw_only=True)
class EffortFindings(Findings):
    """What the equal-effort analysis finds (the verdicts: bst-beyond-front, bst-beyond-lqr, bst-beyond-linear,
    bst-less-surge, bst-less-surge-after-reaching, bst-c2-mismatch)."""

    runs: bool  # whether the grid ran (it needs smc-st and bst)
    grid: Grid
    starts: tuple[tuple[float, float], ...]  # the study's x(0) first
    horizon: float | None = quantity("s")
    c1: float = quantity("1/s")
    gains: tuple[float, float, float]  # the study's (alpha, omega, c2)
    margin: float
    objectives: dict
    efforts: dict
    short: dict
    rows: tuple[EffortRun, ...]  # every run, fallen ones too
    points: tuple[Point, ...]
    fronts: dict  # (effort, objective) -> {law: front}: [(effort, median objective)], each law that ran
    benefits: dict  # (effort, objective) -> (c2's benefit over every start, 5th, 95th percentile) or None
    positions: dict  # (effort, objective) -> "beyond", "on", "behind" or "outside"
    baselines: tuple[str, ...] = ()  # the baselines that ran (`fronts.BASELINES` the study runs)
    baseline_benefits: dict  # (baseline, effort, objective) -> bst's benefit over its front (as `benefits`)
    baseline_positions: dict  # (baseline, effort, objective) -> where bst's front lies against the baseline's
    surge: dict  # start -> (smc-st's, bst's max |u - u_ff| after s first changes sign) at the study's gains
    kick: dict  # start -> (u_bst(0) - u_st(0) measured, c2 s(0)/b(theta0) predicted, s in bst's convention), N
    mismatch: tuple[MismatchRun, ...] = ()
    mismatch_horizon: float | None = quantity("s", None)
    tracks: str = ""  # the criteria in words
    study_model: tuple[float, float] = (0.0, 0.0)  # the controller's pole mass (kg) and half-length (m)

    def points_of(self, controller: str) -> tuple[Point, ...]:
        return tuple(p for p in self.points if p.controller == controller)

    def records(self) -> tuple[Records, ...]:
        keys = tuple(f.name for f in fields(EffortRun))
        mm = (
            "mass",
            "length",
            "c2",
            "loop_gain",
            "bound",
            "fell",
            "steady_state_error",
            "chattering_tv_steady",
            "tracks",
        )
        return (
            Records("beyond_effort.csv", keys, tuple(tuple(getattr(r, k) for k in keys) for r in self.rows)),
            Records("beyond_effort_mismatch.csv", mm, tuple(tuple(getattr(r, k) for k in mm) for r in self.mismatch)),
        )


# --- what runs ------------------------------------------------------------------------------------


def grid_for(study: Study, grid: Grid = GRID) -> Grid:
    """`grid` with the study's own super-twisting gains and c2 in it (the surge is read there), and the
    baselines' own knobs (lqr's r and linear's k/phi as each runs in the study)."""
    g = study.gains
    add = lambda xs, x: tuple(sorted(set(xs) | {x}))  # noqa: E731
    lin = g.of("linear").smc
    return replace(
        grid,
        alphas=add(grid.alphas, g.super_twisting.alpha),
        omegas=add(grid.omegas, g.super_twisting.omega),
        c2s=tuple(c for c in add(grid.c2s, g.bst.c2) if c > 0),
        lqr_rs=add(grid.lqr_rs, g.of("lqr").lqr.r),
        linear_poles=add(grid.linear_poles, lin.k / lin.phi),
    )


def starts_of(study: Study, grid: Grid) -> tuple[tuple[float, float], ...]:
    own = (study.initial.theta, study.initial.theta_dot)
    return (own,) + tuple(s for s in grid.starts if s != own)


def plants_of(grid: Grid) -> tuple[tuple[float, float], ...]:
    return grid.plants if grid.plants is not None else tuple((m, L) for m in grid.masses for L in grid.lengths)


def batches(study: Study, grid: Grid, baselines: tuple[str, ...] = BASELINES) -> tuple[Batch, ...]:
    """The grid's batches: one per (omega, alpha), smc-st and bst at every c2 from every start, one per baseline
    of `baselines` over its knob from every start, and one per pole mass of the mismatched plants."""
    h = capped(study, grid.horizon, study.control_dt)
    hm = capped(study, grid.mismatch_horizon, study.control_dt)
    n = len(starts_of(study, grid)) * (1 + len(grid.c2s))
    out = []
    if h > 0:
        for law in baselines:
            knobs = knobs_of(grid, law)
            out.append(
                Batch(
                    ("beyond", "effort", law),
                    f"equal effort: {law} over {len(knobs)} {KNOBS[law][0]}",
                    baseline_task,
                    (study, grid, law, h),
                    len(knobs) * len(starts_of(study, grid)) * h / study.control_dt,
                )
            )
    if h > 0:
        for w in grid.omegas:
            for a in grid.alphas:
                out.append(
                    Batch(
                        ("beyond", "effort", w, a),
                        f"equal effort at alpha = {a:g}, omega = {w:g}: smc-st and bst over {len(grid.c2s)} c2",
                        task,
                        (study, grid, w, a, h),
                        n * h / study.control_dt,
                    )
                )
    plants = plants_of(grid)
    if hm > 0:
        for m in sorted({m for m, _ in plants}):
            mine = tuple(p for p in plants if p[0] == m)
            out.append(
                Batch(
                    ("beyond", "effort", "mismatch", m),
                    f"bst over {len(grid.mismatch_c2s)} c2 on {len(mine)} plants of pole mass x{m:.3g}",
                    mismatch_task,
                    (study, grid, mine, hm),
                    len(mine) * len(grid.mismatch_c2s) * hm / study.control_dt,
                )
            )
    return tuple(out)


def plan(study: Study) -> Plan:
    """The study's grid (it needs both smc-st and bst), with the baselines the study runs."""
    laws, missing = pick(study, ("smc-st", "bst"))
    base, _ = pick(study, BASELINES)
    grid = grid_for(study)
    h = capped(study, grid.horizon, study.control_dt)
    hm = capped(study, grid.mismatch_horizon, study.control_dt)
    runs = batches(study, grid, base) if len(laws) == 2 else ()
    return Plan(laws + base, missing, ((None, h), ("mismatch", hm)), runs)


def reduce(study: Study, trace) -> dict:
    """What the analysis keeps of a trace: u(0), s(0), the RMS of u - u_ff and max |u - u_ff| after s first
    changes sign (with that time; None when it never does, or the law has no s: lqr)."""
    t, u = np.asarray(trace["t"]), np.asarray(trace["u"])
    du = u - feedforward_force(study, t)
    out = {"u0": float(u[0]), "rms": float(np.sqrt(np.mean(du * du)))}
    s = np.asarray(trace["s"]) if "s" in trace else None
    if s is None or not np.isfinite(s[0]):
        return out
    flip = np.flatnonzero(np.sign(s) != np.sign(s[0])) if s[0] != 0 else np.array([0])
    out["s0"] = float(s[0])
    if len(flip):
        out |= {"surge": float(np.max(np.abs(du[flip[0] :]))), "crossing": float(t[flip[0]])}
    return out


def _from_starts(study: Study, st: Study, grid: Grid, laws, *, engine: str):
    """Each (controller, tag) of `laws` run from every start of the grid in one batch on `st`: per run, the
    controller, its tag, the start, when it fell, its metrics and what `reduce` keeps of its trace."""
    todo = [(ctrl, tag, th, thd) for ctrl, tag in laws for th, thd in starts_of(study, grid)]
    runs = [
        run_of(st, st.plant, st.initial.model_copy(update={"theta": th, "theta_dot": thd}), st.perturbation, True)
        for _, _, th, thd in todo
    ]
    for (ctrl, tag, th, thd), r in zip(todo, run_batch(st, [x[0] for x in todo], runs, engine=engine)):
        keep = reduce(st, r.trace) if r.fell is None and r.trace is not None and len(r.trace) else {}
        metrics = {k: r.metrics.get(k) for k in ("u_max", "reach_time", "sliding_time", "mse")}
        yield ctrl, tag, th, thd, r.fell, metrics, keep


def task(
    study: Study, grid: Grid, omega: float, alpha: float, horizon: float, *, engine: str = "native"
) -> tuple[EffortRun, ...]:
    """smc-st and bst (every c2 of the grid) at (alpha, omega) from every start: the numbers of `EffortRun`."""
    st = derive(study, horizon=horizon, steady=horizon / 3)
    model = analytic.Params.of(st.controller_model)
    laws = [
        (controllers.make("smc-st" if c2 is None else "bst", gains_at(st.gains, alpha, omega, c2), model=model), c2)
        for c2 in (None,) + grid.c2s
    ]
    return tuple(
        EffortRun(ctrl.name, alpha, omega, c2, th, thd, fell, **metrics, **keep)
        for ctrl, c2, th, thd, fell, metrics, keep in _from_starts(study, st, grid, laws, engine=engine)
    )


# A baseline's effort knob: (its name in words, the gain block and field it sets, the EffortRun field).
KNOBS = {"lqr": ("values of r", "lqr", "lqr_r"), "linear": ("reaching poles k/phi", "smc", "linear_pole")}


def knobs_of(grid: Grid, law: str) -> tuple[float, ...]:
    return grid.lqr_rs if law == "lqr" else grid.linear_poles


def _baseline_gains(g, law: str, knob: float):
    """The study's gains of `law` with its knob at `knob`: lqr's r, or linear's k = knob phi (phi held)."""
    own = g.of(law)
    if law == "lqr":
        return own.model_copy(update={"lqr": own.lqr.model_copy(update={"r": knob})})
    return own.model_copy(update={"smc": own.smc.model_copy(update={"k": knob * own.smc.phi})})


def baseline_task(
    study: Study, grid: Grid, law: str, horizon: float, *, engine: str = "native"
) -> tuple[EffortRun, ...]:
    """The baseline `law` at every knob of the grid from every start: the numbers of `EffortRun`."""
    st = derive(study, horizon=horizon, steady=horizon / 3)
    model = analytic.Params.of(st.controller_model)
    laws = [  # lqr's gain is designed for the control period
        (
            controllers.make(law, _baseline_gains(st.gains, law, knob), model=model).at(
                st.control_dt, st.reference.frequency
            ),
            knob,
        )
        for knob in knobs_of(grid, law)
    ]
    field = KNOBS[law][2]
    return tuple(
        # past the kick (surge, crossing) is the super-twisting laws' reading: u(0) and the RMS only
        EffortRun(
            law, None, None, None, th, thd, fell, **metrics, u0=keep.get("u0"), rms=keep.get("rms"), **{field: knob}
        )
        for _, knob, th, thd, fell, metrics, keep in _from_starts(study, st, grid, laws, engine=engine)
    )


# --- what it finds --------------------------------------------------------------------------------


def findings_of(study: Study, grid: Grid, rows, mismatch=(), *, runs: bool = True) -> EffortFindings:
    """The findings of the grid's `rows` and `mismatch` runs (the study's, or `make effort`'s full grids)."""
    starts = starts_of(study, grid)
    table = Table.of(rows, starts)
    pts = points(table)
    fr = table.fronts(*table.summary(np.arange(len(starts))))
    base = tuple(n for n in BASELINES if any(r.controller == n for r in rows))
    every = benefits(table, ("smc-st", *base)) if rows else {}
    ben = {k[1:]: v for k, v in every.items() if k[0] == "smc-st"}
    ben_base = {k: v for k, v in every.items() if k[0] != "smc-st"}
    g = study.gains
    gains = (g.super_twisting.alpha, g.super_twisting.omega, g.bst.c2)
    at = {}
    for r in rows:
        if r.alpha == gains[0] and r.omega == gains[1] and (r.c2 is None or r.c2 == gains[2]):
            at.setdefault((r.theta0, r.theta_dot0), {})[r.controller] = r
    surge, kick = {}, {}
    model = analytic.Params.of(study.controller_model)
    for s, d in at.items():
        a, b = d.get("smc-st"), d.get("bst")
        surge[s] = tuple(None if x is None or x.fell is not None else x.surge for x in (a, b))
        if a is not None and b is not None and a.u0 is not None and b.u0 is not None:
            kick[s] = (b.u0 - a.u0, gains[2] * b.s0 / float(analytic.b(model, s[0])))
    positions = {k: rules.position(*(v[1:] if v else (None, None))) for k, v in ben.items()}
    positions_base = {k: rules.position(*(v[1:] if v else (None, None))) for k, v in ben_base.items()}
    own = starts[0]
    st_own, bst_own = (at.get(own, {}).get(n) for n in ("smc-st", "bst"))
    vs = []
    if runs:
        label = lambda k: (SHORT[k[0]], SHORT[k[1]])  # noqa: E731
        vs.append(rules.beyond_front({label(k): v for k, v in ben.items()}, starts=len(starts)))
        for n in base:
            mine = {label(k[1:]): v for k, v in ben_base.items() if k[0] == n}
            vs.append(rules.beyond_front(mine, starts=len(starts), against=n))
    vs.append(
        rules.less_surge(
            None if bst_own is None or bst_own.fell is not None else bst_own.u_max,
            None if st_own is None or st_own.fell is not None else st_own.u_max,
            u0_st=None if st_own is None else st_own.u0,
            kick=kick.get(own),
        )
    )
    if runs:
        vs.append(rules.less_surge_after_reaching(surge))
        bound_text = ", ".join(
            f"{r.plant}: g = {r.loop_gain:.3g}, c2 >= {r.bound:.3g}" for r in mismatch if r.c2 == grid.mismatch_c2s[0]
        )
        vs.append(
            rules.linear_term(mismatch, prediction=f"c1 (1/g - 1), c1 = {g.bst.c1:g}: {bound_text}" if mismatch else "")
        )
    return EffortFindings(
        runs=runs,
        grid=grid,
        starts=starts,
        horizon=capped(study, grid.horizon, study.control_dt),
        c1=g.bst.c1,
        gains=gains,
        margin=rules.FRONT_MARGIN,
        objectives=OBJECTIVES,
        efforts=EFFORTS,
        short=SHORT,
        rows=tuple(rows),
        points=tuple(pts),
        fronts=fr,
        benefits=ben,
        positions=positions,
        baselines=base,
        baseline_benefits=ben_base,
        baseline_positions=positions_base,
        surge=surge,
        kick=kick,
        mismatch=tuple(mismatch),
        mismatch_horizon=capped(study, grid.mismatch_horizon, study.control_dt),
        tracks=criteria.describe(TRACKS),
        study_model=(study.controller_model.pole_mass, study.controller_model.pole_half_length),
        verdicts=tuple(vs),
    )


FIGURE = Figure(
    "beyond_equal_effort.png",
    "Analysis 4: equal effort, c2's benefit, the surge and the mismatched plants",
    beyond_figures.equal_effort,
    lambda r: {"findings": summarize(r)},
    waits=lambda r: r.beyond_setup.keys("effort"),
    analysis="effort",
)


@analysis("effort", plan=plan, figure=FIGURE, who="smc-st and bst")  # and the baselines the study runs
def summarize(res) -> EffortFindings:
    """The study's grid: fronts, c2's benefit with its interval, the surge, the mismatched plants, the verdicts."""
    pl = res.beyond_setup.plan("effort")
    got = res.beyond.get("effort", ())
    rows = [r for r in got if isinstance(r, EffortRun)]
    mismatch = [r for r in got if isinstance(r, MismatchRun)]
    return findings_of(res.study, grid_for(res.study), rows, mismatch, runs=pl.runs)
