"""The cart on a rail: every controller with end stops at +-1 m (report 6.6).

The paper's model has no cart position; MuJoCo's cart rolls freely. On a rail (`plant.rail`, the
slider's joint limit): when each cart reaches a stop, what the pole does then (the impact and the
fixed-pivot fall predicted from the state one sample before it), and when it falls. No law of the
paper reads the cart, so whether their carts fit is a consistency check; the laws that regulate the
cart (`verdicts.rail.REGULATES_CART`: lqr) run too, at the study's gains, whether the study lists
them or not, with and without the rail: they are the test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stc_mujoco.analysis import signals, theory
from stc_mujoco.analysis.findings import Findings, Records, quantity
from stc_mujoco.analysis.verdicts import rail as rules
from stc_mujoco.config import Plant, Study
from stc_mujoco.control import controllers
from stc_mujoco.control.controllers import REGISTRY
from stc_mujoco.outputs import beyond_figures
from stc_mujoco.study.analyses.common import TRACE_POINTS, Batch, Plan, capped, derive, pick, run_batch, run_of
from stc_mujoco.study.analyses.registry import analysis
from stc_mujoco.study.figure import Figure

RAIL = 1.0  # m: end stops at +-1 m
HORIZON = 20.0  # s


@dataclass(frozen=True)
class RailRecord:
    """One controller on the rail: when the cart reaches a stop (s), its speed just before (m/s), the pole
    rate (rad/s) before and once the cart has stopped, predicted from the impact, when the pole falls and
    why, that fall predicted from the stop (s), the cart travel (m), and decimated t, x, theta."""

    controller: str
    rail_hit: float | None = quantity("s")
    fell: float | None = quantity("s")
    travel: float | None = quantity("m")
    free_travel: float | None = quantity("m", None)  # with no rail, for the laws run here that the study does not
    fell_reason: str | None = None
    speed: float | None = quantity("m/s", None)
    theta_dot_before: float | None = quantity("rad/s", None)
    theta_dot_after: float | None = quantity("rad/s", None)
    stopped_at: float | None = quantity("s", None)
    theta_dot_predicted: float | None = quantity("rad/s", None)
    fall_predicted: float | None = quantity("s", None)
    trace: dict | None = None


@dataclass(frozen=True, kw_only=True)
class RailFindings(Findings):
    """What the rail analysis finds (the verdicts: fits-rail, fits-rail-regulated)."""

    rail: float = quantity("m")
    rows: tuple[RailRecord, ...]
    time_constant: float = quantity("s")  # sqrt(4 L / (3 g)): the pole on a fixed pivot
    swing: float = quantity("m")  # `cart_swing`: the drift-free cart motion that tracking the reference asks for

    def row(self, name: str) -> RailRecord | None:
        return next((r for r in self.rows if r.controller == name), None)

    def records(self) -> tuple[Records, ...]:
        keys = (
            "rail_hit",
            "speed",
            "theta_dot_before",
            "theta_dot_after",
            "theta_dot_predicted",
            "stopped_at",
            "fell",
            "fell_reason",
            "fall_predicted",
            "travel",
            "free_travel",
        )
        rows = tuple((r.controller,) + tuple(getattr(r, k) for k in keys) for r in self.rows)
        return (Records("beyond_rail.csv", ("controller", *keys), rows),)


def cart_swing(study: Study) -> float:
    """|gamma| a (m): the amplitude of the drift-free cart motion gamma x_d along the study's reference
    x_d = a sin(w t) (`control.lqr.cart_ratio`, docs/method.md section 4.5). Tracking x_d exactly gives
    x'' = beta x_d, so x = gamma x_d plus a drift: a law that tracks and keeps the cart from drifting
    needs a rail of at least +-|gamma| a about its centre."""
    from stc_mujoco.control import lqr  # scipy.linalg (0.35 s to import), for the one number

    model = controllers.of_study("lqr", study).model
    return abs(lqr.cart_ratio(model, study.reference.frequency)) * study.reference.amplitude


def extra_laws(study: Study) -> tuple[str, ...]:
    """The laws that regulate the cart, registered and not in the study: run here as the test's subject."""
    return tuple(n for n in rules.REGULATES_CART if n in REGISTRY and n not in study.controllers)


def plan(study: Study) -> Plan:
    laws, missing = pick(study, tuple(study.controllers))
    extra = extra_laws(study)
    h = capped(study, HORIZON, study.control_dt)
    batches = ()
    if laws and h > 0:
        batches = (
            Batch(
                ("beyond", "rail"),
                f"rail of +-{RAIL:g} m: {len(laws) + len(extra)} controllers",
                task,
                (study, laws + extra, extra, RAIL, h),
                (len(laws) * 2.0 + len(extra) * h) / study.control_dt,  # they stop when the pole falls, ~2 s in
            ),
        )
    return Plan(laws + extra, missing, ((None, h),), batches)


def task(study: Study, names, extra, rail: float, horizon: float, *, engine: str = "native") -> tuple[RailRecord, ...]:
    """A `RailRecord` per controller with end stops at +-`rail`: the pole rate before and once the cart
    has stopped (its velocity has changed sign), and the fall predicted from the stop
    (`theory.impact_rate`, `theory.fixed_pivot_fall_time`); the laws of `extra` also with no rail."""
    st = derive(study, horizon=horizon)
    plant = Plant.model_validate({**st.plant.model_dump(), "rail": rail})
    ctrls = [controllers.of_study(n, st) for n in names] + [controllers.of_study(n, st) for n in extra]
    runs = [run_of(st, plant, st.initial, st.perturbation, True) for _ in names]
    runs += [run_of(st, st.plant, st.initial, st.perturbation, False) for _ in extra]
    results = run_batch(st, ctrls, runs, engine=engine)
    free = {n: r.metrics.get("cart_travel") for n, r in zip(extra, results[len(names) :])}
    out = []
    p = st.plant
    for n, r in zip(names, results):
        m = r.metrics
        rec = {
            "rail_hit": m.get("rail_hit"),
            "fell": r.fell,
            "fell_reason": r.fell_reason,
            "travel": m.get("cart_travel"),
            "free_travel": free.get(n),
        }
        tr = r.trace
        hit = m.get("rail_hit")
        if tr is not None and hit is not None:
            k = int(round(hit / st.control_dt))
            kb = max(k - 1, 0)
            v0, th0, thd0 = float(tr["cart_v"][kb]), float(tr["theta"][kb]), float(tr["theta_dot"][kb])
            stopped = np.flatnonzero(tr["cart_v"][k:] * np.sign(v0) <= 0)
            ks = k + int(stopped[0]) if len(stopped) else None
            thd_pred = theory.impact_rate(thd0, v0, th0, half_length=p.pole_half_length)
            fall = theory.fixed_pivot_fall_time(th0, thd_pred, gravity=p.gravity, half_length=p.pole_half_length)
            rec |= {
                "speed": v0,
                "theta_dot_before": thd0,
                "theta_dot_after": None if ks is None else float(tr["theta_dot"][ks]),
                "stopped_at": None if ks is None else ks * st.control_dt,
                "theta_dot_predicted": thd_pred,
                "fall_predicted": None if fall is None else kb * st.control_dt + fall,
            }
        rec["trace"] = signals.decimate(tr, ("t", "cart_x", "theta"), TRACE_POINTS) if tr is not None else None
        out.append(RailRecord(n, **rec))
    return tuple(out)


def free_crossing(res, name: str, rail: float) -> float | None:
    """When the study's own run of `name` (no rail) first reaches |x| >= rail (s), None if it never does."""
    r = res.mujoco.get(name)
    if r is None or r.trace is None or "cart_x" not in r.trace:
        return None
    hit = np.flatnonzero(np.abs(r.trace["cart_x"]) >= rail)
    return float(r.trace["t"][hit[0]]) if len(hit) else None


def _figure_data(r) -> dict:
    f = summarize(r)
    laws = r.beyond_setup.laws("rail")
    return {
        "rail_traces": {row.controller: row.trace for row in f.rows},
        "free_traces": {n: r.mujoco[n].trace for n in laws if n in r.mujoco},
        "rail": f.rail,
        "fell": {row.controller: row.fell for row in f.rows},
    }


FIGURE = Figure(
    "beyond_cart_rail.png",
    f"The cart on a rail of +-{RAIL:g} m: end stop and fall",
    beyond_figures.cart_rail,
    _figure_data,
    waits=lambda r: (
        r.beyond_setup.keys("rail") + tuple(("mujoco", n) for n in r.beyond_setup.laws("rail") if n in r.names)
    ),
    analysis="rail",
)


@analysis("rail", plan=plan, figure=FIGURE, who="controllers")
def summarize(res) -> RailFindings:
    """Per controller when it hits the stop, the pole's rate jump, when it falls, the predictions from the
    impact, and the verdict."""
    rows = res.beyond.get("rail", ())
    loose = [r for r in rows if r.controller not in rules.REGULATES_CART]  # the cart-regulating laws apart
    crossings = [c for c in (free_crossing(res, r.controller, RAIL) for r in loose) if c is not None]
    pred = (
        f"the runs with no rail pass ±{RAIL:g} m between {min(crossings):.3g} and {max(crossings):.3g} s"
        if crossings
        else ""
    )
    own = {}  # with no rail: run here, or the study's own run where the study has none
    if res.study.plant.rail is None:
        own = {n: r.metrics.get("cart_travel") for n, r in res.mujoco.items()}
    free = {r.controller: own.get(r.controller) if r.free_travel is None else r.free_travel for r in rows}
    free = {n: v for n, v in free.items() if n in rules.REGULATES_CART and v is not None}
    swing = cart_swing(res.study)
    pred_reg = "; ".join(
        [
            f"tracking x_d moves the cart by ±{swing:.3g} m (γ x_d) without drift, "
            + ("beyond" if swing > RAIL else "within")
            + f" ±{RAIL:g} m"
        ]
        + [f"with no rail {n}'s cart travels {v:.3g} m" for n, v in free.items()]
    )
    vs = []
    for regulated in (False, True):  # the laws that do not read the cart (a consistency check), then those that do
        part = [r for r in rows if (r.controller in rules.REGULATES_CART) == regulated]
        if part:
            hits, falls = {r.controller: r.rail_hit for r in part}, {r.controller: r.fell for r in part}
            vs.append(
                rules.fits_rail(
                    hits, RAIL, falls=falls, prediction=pred_reg if regulated else pred, regulated=regulated
                )
            )
    p = res.study.plant
    return RailFindings(
        rail=RAIL,
        rows=tuple(rows),
        time_constant=theory.fixed_pivot_time_constant(gravity=p.gravity, half_length=p.pole_half_length),
        swing=swing,
        verdicts=tuple(vs),
    )
