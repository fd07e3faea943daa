"""The paper's printed numbers (docs/method.md section 7) as data, for the side-by-side report.

Each value keeps the text as printed (so the report quotes it exactly) and, where the
text is a number or a bound, its meaning: `relation` is "=" (a value), "<" or ">" (a
bound) or "~" (an approximate value, "about 5 s"). Units are the metric's: rad, s, N,
rad^2. Keys of the tables are registry names (`stc_mujoco.control.controllers.REGISTRY`) and
metric names (`stc_mujoco.analysis.metrics.METRIC_KEYS`).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperValue:
    """One printed number: its text as printed, the number, how to read it."""

    text: str  # as printed in the paper (docs/method.md section 7 spelling)
    value: float  # the number in the text
    relation: str = "="  # "=", "<", ">" or "~"


def _v(text: str, relation: str = "=") -> PaperValue:
    number = text.lstrip("<>~ ").removesuffix(" s").strip()
    return PaperValue(text, float(number), relation)


# Table 4 (printed in two parts): sliding-surface convergence, |s| < 1e-4.
# law of Table 2 -> controller, (convergence time, error when reaching the surface).
TABLE4_LAWS = {
    "sign": "smc-sign",
    "eps-sign": "smc-eps-sign",
    "sat": "smc-sat",
    "tanh": "smc-tanh",
    "tanh-delta": "smc-tanh-delta",
    "tanh-rho": "smc-tanh-rho",
    "super-twisting": "smc-st",
}
TABLE4: dict[str, dict[str, PaperValue]] = {
    "smc-sign": {"sliding_time": _v("5 s"), "error_at_sliding": _v("0.0003")},
    "smc-eps-sign": {"sliding_time": _v("10 s"), "error_at_sliding": _v("3.51e-5")},
    "smc-sat": {"sliding_time": _v("10 s"), "error_at_sliding": _v("3.96e-5")},
    "smc-tanh": {"sliding_time": _v("> 20 s", ">"), "error_at_sliding": _v("0.0073")},
    "smc-tanh-delta": {"sliding_time": _v("> 20 s", ">"), "error_at_sliding": _v("0.00048")},
    "smc-tanh-rho": {"sliding_time": _v("> 20 s", ">"), "error_at_sliding": _v("0.0261")},
    "smc-st": {"sliding_time": _v("2 s"), "error_at_sliding": _v("3.038e-6")},
}

# Table 5: per Table 2 law, steady-state error, reach time, overshoot, chattering, MSE.
# Its printed values did not survive the PDF extraction (only the caption did).
TABLE5: dict[str, dict[str, PaperValue]] | None = None
TABLE5_NOTE = (
    "the paper's Table 5 values did not survive the PDF extraction (only its caption is in the "
    "text): no printed value to compare with, none invented"
)

# Table 6: feedback linearization, super-twisting SMC, backstepping super-twisting.
TABLE6: dict[str, dict[str, PaperValue]] = {
    "fl": {
        "steady_state_error": _v("0.0003"),
        "reach_time": _v("< 8 s", "<"),
        "u_max": _v("1.23"),
        "u_peak_to_peak": _v("2.48"),
        "mse": _v("125.752"),
    },
    "smc-st": {
        "steady_state_error": _v("0"),
        "reach_time": _v("< 2 s", "<"),
        "u_max": _v("1.7"),
        "u_peak_to_peak": _v("2.35"),
        "mse": _v("0.0101"),
    },
    "bst": {
        "steady_state_error": _v("0"),
        "reach_time": _v("< 1.4 s", "<"),
        "u_max": _v("1.7"),
        "u_peak_to_peak": _v("2.35"),
        "mse": _v("0.0042"),
    },
}

# The linear baselines (docs/method.md 4.5) run beside Table 6's controllers, from the same runs: not in the
# paper, so no printed value (the report says so, and invents none).
TABLE6_BASELINES = ("lqr", "linear")
NOT_IN_PAPER = "not in the paper"

# Table 7: convergence to the sliding surface (|s| < 1e-4).
TABLE7: dict[str, dict[str, PaperValue]] = {
    "bst": {"sliding_time": _v("1 s"), "error_at_sliding": _v("5.94e-5")},
    "smc-st": {"sliding_time": _v("2 s"), "error_at_sliding": _v("2.2e-5")},
}

# Section 2.2 / Figures 4-5: "the error converges to zero in about 5 seconds".
FL_CONVERGENCE = PaperValue("about 5 s", 5.0, "~")
ABOUT_TOLERANCE = 0.3  # "about x" is read as within +-30 % of x

# The qualitative claims of section 7, in order; `analysis.verdicts.paper` decides each from numbers.
CLAIMS = {
    "st-chattering": "super-twisting removes the chattering of sign(s) (Tables 3, 5, Figures 6-7)",
    "st-tracks-best": "super-twisting tracks best of the Table 2 laws (Figure 6)",
    "bst-reaches-reference-faster": "backstepping super-twisting reaches the reference faster than super-twisting SMC "
    "(Table 6, Figures 10-12)",
    "bst-reaches-surface-faster": "backstepping super-twisting reaches the sliding surface faster than "
    "super-twisting SMC (Table 7, Figure 13)",
    "bst-lowest-mse": "backstepping super-twisting has the lowest MSE of the Table 6 controllers (Table 6)",
    "bst-lowest-mse-all": "backstepping super-twisting has the lowest MSE of all (the wider reading: every "
    "controller the study runs)",
    "fl-converges-5s": "feedback linearization's error converges in about 5 s (Figures 4, 5)",
}

# Display names of the controllers in the paper's words (and of the baselines, not in the paper).
PAPER_NAMES = {
    "fl": "feedback linearization",
    "smc-sign": "SMC, sign(s)",
    "smc-eps-sign": "SMC, eps-sign(s)",
    "smc-sat": "SMC, sat(s)",
    "smc-tanh": "SMC, tanh(s)",
    "smc-tanh-delta": "SMC, tanh(s/delta)",
    "smc-tanh-rho": "SMC, tanh(rho s)",
    "smc-st": "super-twisting SMC",
    "bst": "backstepping super-twisting",
    "bst-sign": "backstepping, printed k sign(s)",
    "bst-corrected": "backstepping super-twisting, corrected",
    "lqr": "LQR on the full state, baseline",
    "linear": "linear law on smc's surface, baseline",
}


def all_values() -> list[tuple[str, str, str, PaperValue]]:
    """Every printed number: (table, controller, metric, value), in report order."""
    out = []
    for table, data in (("Table 4", TABLE4), ("Table 6", TABLE6), ("Table 7", TABLE7)):
        for ctrl, row in data.items():
            for metric, value in row.items():
                out.append((table, ctrl, metric, value))
    out.append(("Section 2.2", "fl", "reach_time", FL_CONVERGENCE))
    return out
