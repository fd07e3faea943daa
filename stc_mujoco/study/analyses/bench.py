"""The bench: every controller of the study on its bench-sized plant, with and without the outer
cart-position loop (report section 6, the bench).

The paper's laws regulate the pole only; on a bench the cart runs on a rail of a few decimetres
behind a force-limited, lagging motor, read through encoders. This analysis runs where the study
gives an outer loop (`gains.outer`, or a controller's own under `gains.per_controller`;
`studies/bench.yaml` does): the study's own MuJoCo runs are the runs *with* it, and one batch runs
every controller again on the same plant, sensor and initial state *without* it (`gains.outer`
0, 0). Per run: whether the pole stays up for the whole run and the cart on the rail
(`analysis.verdicts.bench.status`), the steady error (max |theta - x_d| over the steady window),
the force ripple (RMS of the applied force minus its 20 ms trailing mean, and its peak-to-peak,
over the steady window) and the cart travel (max |x|): the metrics of docs/method.md section 5.
A study without an outer loop runs nothing here and the report has no section for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from stc_mujoco import resolve
from stc_mujoco.analysis import signals
from stc_mujoco.analysis.findings import Findings, Records, quantity
from stc_mujoco.analysis.verdicts import bench as rules
from stc_mujoco.config import Study
from stc_mujoco.control import controllers
from stc_mujoco.control.registry import ALL, GROUPS
from stc_mujoco.outputs import bench_figures
from stc_mujoco.study.analyses.common import TRACE_POINTS, Batch, Plan, run_batch, run_of
from stc_mujoco.study.analyses.registry import analysis
from stc_mujoco.study.figure import Figure

SIGNALS = ("t", "theta", "cart_x", "u_applied")  # of each run, decimated, for the figure


@dataclass(frozen=True)
class BenchRun:
    """One controller on the bench, with (`outer`) or without the outer loop: when the pole fell and why,
    when the cart reached a stop, the steady error, the force ripple and peak-to-peak over the steady
    window, the cart travel, and its decimated t, theta, cart_x, u_applied."""

    controller: str
    outer: bool
    fell: float | None = quantity("s", None)
    fell_reason: str | None = None
    rail_hit: float | None = quantity("s", None)
    steady_error: float | None = quantity("rad", None)
    ripple: float | None = quantity("N", None)
    force_peak_to_peak: float | None = quantity("N", None)
    travel: float | None = quantity("m", None)
    trace: dict | None = None

    @property
    def status(self) -> str:
        return rules.status(self.fell, self.rail_hit)


@dataclass(frozen=True, kw_only=True)
class BenchFindings(Findings):
    """What the bench finds: its limits, the outer loop's gains and every run (verdicts: as published, with
    the outer loop)."""

    rail: float | None = quantity("m")
    force_limit: float | None = quantity("N")
    kp: float = quantity("rad/m")
    kd: float = quantity("rad s/m")
    omega_n: float = quantity("rad/s")  # the cart's closed loop once the pole follows: sqrt(g kp)
    zeta: float | None = quantity("")  # g kd / (2 omega_n); None without kp
    horizon: float = quantity("s")
    steady_window: float = quantity("s")
    paper_laws: tuple[str, ...] = ()
    tuned: tuple[str, ...] = ()  # the controllers with gains of their own (gains.per_controller)
    runs: tuple[BenchRun, ...] = ()

    def run(self, name: str, outer: bool) -> BenchRun | None:
        return next((r for r in self.runs if r.controller == name and r.outer == outer), None)

    def records(self) -> tuple[Records, ...]:
        keys = ("status", "fell", "fell_reason", "rail_hit", "steady_error", "ripple", "force_peak_to_peak", "travel")
        rows = tuple(
            (r.controller, "with" if r.outer else "without") + tuple(getattr(r, k) for k in keys) for r in self.runs
        )
        return (Records("beyond_bench.csv", ("controller", "outer_loop", *keys), rows),)


def enabled(study: Study) -> bool:
    """Whether the study gives an outer loop to any of its controllers (lqr, which regulates the cart, reads none)."""
    return any(study.gains.of(n).outer.active for n in study.controllers if n != "lqr")


def without_outer(study: Study) -> Study:
    """The study with no outer loop: `gains.outer` 0, 0, and none in any controller's own gains."""
    doc = study.model_dump(exclude_unset=True)
    doc.setdefault("gains", {})["outer"] = {"kp": 0.0, "kd": 0.0}
    for own in doc["gains"].get("per_controller", {}).values():
        own.pop("outer", None)
    return resolve.parse_study(doc, source="the bench study without its outer loop", roots=study.roots)


def measure(name: str, outer: bool, result) -> BenchRun:
    """A `BenchRun` from an engine result (its metrics and its kept trace)."""
    m, tr = result.metrics, result.trace
    return BenchRun(
        name,
        outer,
        fell=result.fell,
        fell_reason=result.fell_reason,
        rail_hit=m.get("rail_hit"),
        steady_error=m.get("steady_state_error"),
        ripple=m.get("u_hf_rms_steady"),
        force_peak_to_peak=m.get("u_peak_to_peak"),
        travel=m.get("cart_travel"),
        trace=None if tr is None else signals.decimate(tr, SIGNALS, TRACE_POINTS),
    )


def plan(study: Study) -> Plan:
    if not enabled(study):
        return Plan()
    laws = tuple(study.controllers)
    st = without_outer(study)
    batch = Batch(
        ("beyond", "bench"),
        f"the bench without the outer loop: {len(laws)} controllers",
        task,
        (st, laws),
        len(laws) * study.horizon / study.control_dt,
    )
    return Plan(laws, (), ((None, study.horizon),), (batch,))


def task(study: Study, names, *, engine: str = "native") -> tuple[BenchRun, ...]:
    """Every controller of `names` on the study's plant, sensor and initial state (the study as given: here
    the one without the outer loop), traces kept."""
    ctrls = [controllers.of_study(n, study) for n in names]
    runs = [run_of(study, study.plant, study.initial, study.perturbation, True) for _ in ctrls]
    return tuple(measure(n, False, r) for n, r in zip(names, run_batch(study, ctrls, runs, engine=engine)))


def _figure_data(r) -> dict:
    f = summarize(r)
    return {
        "without": {x.controller: x.trace for x in f.runs if not x.outer},
        "with_outer": {x.controller: x.trace for x in f.runs if x.outer},
        "fell": {o: {x.controller: x.fell for x in f.runs if x.outer == o} for o in (False, True)},
        "rail": f.rail,
        "force_limit": f.force_limit,
        "kp": f.kp,
        "kd": f.kd,
    }


FIGURE = Figure(
    "beyond_bench.png",
    "The bench: cart position and applied force of every controller, with and without the outer loop",
    bench_figures.bench,
    _figure_data,
    waits=lambda r: r.beyond_setup.keys("bench") + tuple(("mujoco", n) for n in r.beyond_setup.laws("bench")),
    analysis="bench",
)


@analysis("bench", plan=plan, figure=FIGURE, who="an outer loop (gains.outer)", optional=True)
def summarize(res) -> BenchFindings:
    """Every controller with (the study's runs) and without (this analysis' batch) the outer loop, and the
    verdicts on the paper's controllers."""
    st = res.study
    omega_n = math.sqrt(st.plant.gravity * st.gains.outer.kp)  # x'' + g kd x' + g kp x = 0 (docs/method.md 4.6)
    without = res.beyond.get("bench", ())
    names = [r.controller for r in without]
    with_outer = tuple(measure(n, True, res.mujoco[n]) for n in names if n in res.mujoco)
    paper = tuple(n for n in names if n in GROUPS[ALL])
    status = {(r.controller, r.outer): r.status for r in (*without, *with_outer)}
    verdicts = (
        rules.as_published({n: status[(n, False)] for n in paper}),
        rules.with_outer_loop(
            {n: status[(n, True)] for n in paper if (n, True) in status}, st.gains.outer.kp, st.gains.outer.kd
        ),
    )
    return BenchFindings(
        rail=st.plant.rail,
        force_limit=st.plant.force_limit,
        kp=st.gains.outer.kp,
        kd=st.gains.outer.kd,
        omega_n=omega_n,
        zeta=st.plant.gravity * st.gains.outer.kd / (2 * omega_n) if omega_n > 0 else None,
        horizon=st.horizon,
        steady_window=st.steady_window,
        paper_laws=paper,
        tuned=tuple(n for n in names if st.gains.per_controller.get(n)),
        runs=tuple(r for n in names for r in (_one(without, n), _one(with_outer, n)) if r is not None),
        verdicts=verdicts if without else (),
    )


def _one(runs, name: str) -> BenchRun | None:
    return next((r for r in runs if r.controller == name), None)
