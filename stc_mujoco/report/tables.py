"""Tables 4-7 of the paper beside ours, as report sections, and their CSV rows.

A metric that never happened (None) reads "never (...)" with the condition that was not met, a
run that fell "fell at T s", a controller the study does not run "not run" (`verdicts.Lookup`).
Each table is a `model.Section` (written alone as `table4.md`, and inside the report) and the
rows of its CSV (`table4.csv`, full precision).
"""

from __future__ import annotations

from dataclasses import dataclass

from stc_mujoco.analysis import paper_values as pv
from stc_mujoco.analysis.metrics import HF_WINDOW, METRIC_UNITS
from stc_mujoco.analysis.verdicts import Lookup, band_text
from stc_mujoco.outputs.textio import tol, unit_text
from stc_mujoco.report.model import Code, Number, P, S, Section, Strong, T, text

PLANTS = ("mujoco", "analytic")


def name_of(name: str) -> tuple:
    """A controller in the paper's words with its registry name: "feedback linearization (`fl`)"."""
    return text(f"{pv.PAPER_NAMES.get(name, name)} (", Code(name), ")")


QUANTITY = {
    "sliding_time": "convergence time to the surface, |s| < {s_tol}",
    "error_at_sliding": "error when reaching the surface, |e1|",
    "steady_state_error": "steady-state error, max |e1| over the last {window} s",
    "reach_time": "time to reach the desired value, |e1| in the {band} to the end",
    "u_max": "overshoot (u), max |u| over the run",
    "u_max_steady": "overshoot (u), other reading: max |u| over the last {window} s",
    "u_peak_to_peak": "peak-to-peak of u over the last {window} s",
    "mse": "MSE of e1 (Eq. 2.11)",
    "chattering_tv": "chattering: total variation of u per second",
    "chattering_rms_du": "chattering: RMS of du/dt",
    "s_zero_crossing_rate": "zero crossings of s per second after convergence",
    "cart_travel": "cart travel, max |x|",
    "chattering_tv_steady": "chattering: total variation of u per second over the last {window} s",
    "u_hf_rms_steady": "chattering: RMS of u above its {hf} ms mean over the last {window} s",
    "s_amp_steady": "steady |s|, max over the last {window} s",
}


def quantity(key: str, ctx: Lookup) -> str:
    """A metric in words, with the study's tolerance, window and band, and its unit."""
    st = ctx.res.study
    words = QUANTITY[key].format(
        s_tol=tol(ctx.s_tol),
        window=f"{st.steady_window:g}",  # the window used: at most half the horizon
        band=band_text(ctx.band_fraction),
        hf=f"{HF_WINDOW * 1e3:g}",
    )
    unit = unit_text(METRIC_UNITS[key])
    return f"{words} ({unit})" if unit else words


@dataclass(frozen=True)
class PaperTable:
    """One table: its file name, its section (title and body) and its CSV rows."""

    name: str
    section: Section
    csv_header: tuple[str, ...]
    csv_rows: tuple[tuple, ...]


LONG_HEADER = ("controller", "quantity", "paper", "ours, MuJoCo", "ours, analytic", "MuJoCo vs paper")
CSV_HEADER = ("controller", "metric", "unit", "paper", "mujoco", "analytic", "mujoco_vs_paper")


def _row(ctx: Lookup, name: str, key: str, first: bool, paper: str, versus: str) -> tuple[list, tuple]:
    """One metric of one controller: its table row and its CSV row (the paper's text and the comparison given)."""
    md = [
        name_of(name) if first else "",
        quantity(key, ctx),
        paper,
        ctx.cell("mujoco", name, key),
        ctx.cell("analytic", name, key),
        versus,
    ]
    csv = (
        name,
        key,
        unit_text(METRIC_UNITS[key]),
        paper,
        ctx.raw("mujoco", name, key),
        ctx.raw("analytic", name, key),
        versus,
    )
    return md, csv


def long_rows(ctx: Lookup, data: dict, extra: dict | None = None) -> tuple[list, list]:
    """Rows (table, CSV) of a paper table `data` (controller -> metric -> PaperValue).
    `extra` maps a metric to the paper metric whose value it is compared with."""
    md, rows = [], []
    for name, row in data.items():
        keys = list(row)
        if extra:
            for k, base in extra.items():
                keys.insert(keys.index(base) + 1, k)
        for i, key in enumerate(keys):
            p = row[key] if key in row else row[extra[key]]
            a, b = _row(ctx, name, key, i == 0, p.text, ctx.agreement(p, name, key))
            md.append(a)
            rows.append(b)
    return md, rows


def baseline_rows(ctx: Lookup, names, keys) -> tuple[list, list]:
    """Rows (table, CSV) of controllers the paper does not have (`pv.TABLE6_BASELINES`), from the same runs:
    ours on both plants, and "not in the paper" where the paper's value and the comparison would be."""
    pairs = [_row(ctx, n, key, i == 0, pv.NOT_IN_PAPER, pv.NOT_IN_PAPER) for n in names for i, key in enumerate(keys)]
    return [a for a, _ in pairs], [b for _, b in pairs]


def _setup_line(ctx: Lookup) -> tuple:
    st = ctx.res.study
    return text(
        "Ours: ",
        Number(st.horizon, "g", "s"),
        " runs from x(0) = [",
        Number(st.initial.theta, "g"),
        ", ",
        Number(st.initial.theta_dot, "g"),
        "], control period ",
        Number(st.control_dt * 1e3, "g", "ms"),
        f" (zero-order hold), physics {st.integrator} at ",
        Number(st.physics_dt * 1e3, "g", "ms"),
        '; "MuJoCo" is the MuJoCo cart-pole, "analytic" RK4 of Eq. 2.2 with the same step and hold. '
        '"MuJoCo vs paper": our value over the printed one (×), or whether ours meets a printed bound.',
    )


def table4(ctx: Lookup) -> PaperTable:
    md, rows = long_rows(ctx, pv.TABLE4)
    sec = S(
        "Table 4: convergence to the sliding surface, Table 2 laws",
        P("Paper: Table 4 (printed in two parts), |s| < ", Number(ctx.s_tol, "tol"), ". ", _setup_line(ctx)),
        T(LONG_HEADER, md),
    )
    return PaperTable("table4", sec, CSV_HEADER, tuple(rows))


TABLE5_KEYS = (
    "steady_state_error",
    "reach_time",
    "u_max",
    "u_max_steady",
    "u_peak_to_peak",
    "mse",
    "chattering_tv",
    "chattering_rms_du",
    "s_zero_crossing_rate",
)
TABLE5_SHORT = {
    "steady_state_error": "steady-state error (rad)",
    "reach_time": "time to reach (s)",
    "u_max": "max |u| (N)",
    "u_max_steady": "max |u|, last {w} s (N)",
    "u_peak_to_peak": "peak-to-peak u, last {w} s (N)",
    "mse": "MSE (rad²)",
    "chattering_tv": "TV of u (N/s)",
    "chattering_rms_du": "RMS du/dt (N/s)",
    "s_zero_crossing_rate": "s zero crossings (1/s)",
}


def table5(ctx: Lookup) -> PaperTable:
    w = f"{ctx.res.study.steady_window:g}"  # the window used
    header = ["law", "paper"] + [TABLE5_SHORT[k].format(w=w) for k in TABLE5_KEYS]
    blocks = [P(f"Paper: {pv.TABLE5_NOTE}. ", _setup_line(ctx))]
    for plant, title in (("mujoco", "MuJoCo plant"), ("analytic", "analytical plant")):
        md = [[name_of(n), "not extracted"] + [ctx.cell(plant, n, k) for k in TABLE5_KEYS] for n in pv.TABLE4]
        blocks += [P(Strong((title,))), T(header, md)]
    rows = tuple(
        (n, k, unit_text(METRIC_UNITS[k]), "not extracted", ctx.raw("mujoco", n, k), ctx.raw("analytic", n, k), "")
        for n in pv.TABLE4
        for k in TABLE5_KEYS
    )
    return PaperTable("table5", S("Table 5: performance of the Table 2 laws", blocks), CSV_HEADER, rows)


TABLE6_KEYS = ("steady_state_error", "reach_time", "u_max", "u_max_steady", "u_peak_to_peak", "mse")


def table6(ctx: Lookup) -> PaperTable:
    md, rows = long_rows(ctx, pv.TABLE6, extra={"u_max_steady": "u_max"})
    ran = [n for n in pv.TABLE6_BASELINES if ctx.metrics("mujoco", n) is not None]  # only those the study runs
    more_md, more_rows = baseline_rows(ctx, ran, TABLE6_KEYS)
    baselines = ()
    if ran:
        listed = [x for i, n in enumerate(ran) for x in ((", " if i else ""), Code(n))]
        baselines = (
            " Below them, the linear baselines ",
            *listed,
            " (docs/method.md 4.5), from the same runs on both plants: the paper has no value for them.",
        )
    sec = S(
        "Table 6: feedback linearization, super-twisting SMC, backstepping super-twisting",
        P(
            "Paper: Table 6. ",
            _setup_line(ctx),
            ' The paper\'s "overshoot (u)" is compared with two readings '
            "(max |u| over the whole run, and over the steady-state window).",
            *baselines,
        ),
        T(LONG_HEADER, md + more_md),
    )
    rows = rows + more_rows
    return PaperTable("table6", sec, CSV_HEADER, tuple(rows))


def table7(ctx: Lookup) -> PaperTable:
    md, rows = long_rows(ctx, pv.TABLE7)
    sec = S(
        "Table 7: convergence to the sliding surface, super-twisting SMC and backstepping super-twisting",
        P("Paper: Table 7, |s| < ", Number(ctx.s_tol, "tol"), ". ", _setup_line(ctx)),
        T(LONG_HEADER, md),
    )
    return PaperTable("table7", sec, CSV_HEADER, tuple(rows))


def tables(ctx: Lookup) -> list[PaperTable]:
    return [table4(ctx), table5(ctx), table6(ctx), table7(ctx)]
