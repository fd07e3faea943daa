"""Report section 6.5: equal effort, is backstepping's c2 s just more gain, and what is it for?"""

from __future__ import annotations

import math

from stc_mujoco.report.common import Context, joined, n_, t_, verdict_table
from stc_mujoco.report.model import Code, Image, Number, P, S, Section, T, text

_TITLE = "6.5 Equal effort: is backstepping's c2 s just more gain, and what is it for?"
FIGURE = "beyond_equal_effort.png"


def section(ctx: Context) -> Section:
    ef = ctx.findings["effort"]
    return S(_TITLE, blocks(ef, ctx.image("equal effort", FIGURE)))


def _starts(starts) -> tuple:
    out = []
    for i, (a, b) in enumerate(starts):
        out += (["; "] if i else []) + ["(", Number(a, "g"), ", ", Number(b, "g"), ")"]
    return tuple(out)


def _pct(x) -> Number | str:
    return "—" if x is None else Number(100 * x, "+.1f", "%")


def blocks(ef, image: Image | None) -> list:
    """The subsection's blocks from the effort findings (the study's grid, or `make effort`'s full one)."""
    g = ef.grid
    margin = Number(ef.margin * 100, "g", "%")
    alpha, omega, c2 = ef.gains
    out = [
        P(
            Code("bst"),
            " differs from super-twisting SMC only by the linear term c2 s (with c2 = 0 the two compute the same force: "
            "docs/method.md, erratum 6). Symmetric: ",
            Code("smc-st"),
            " over alpha in ",
            joined(g.alphas),
            " and omega in ",
            joined(g.omegas),
            ", ",
            Code("bst"),
            " over the same grid times c2 in ",
            joined(g.c2s),
            " (c1 = ",
            Number(ef.c1, "g"),
            "), each gain point from ",
            Number(len(ef.starts)),
            " initial states (θ0 rad, θ̇0 rad/s): ",
            _starts(ef.starts),
            " (the paper's first), ",
            t_(ef.horizon),
            " s runs. Effort over the set, not one kick at t = 0: the largest peak |u| over the starts (what an "
            "actuator must deliver), and the RMS of u − u_ff averaged over them (u_ff the ideal feedforward: the "
            "force spent beyond tracking). Performance: the median over the starts of the reach time, the sliding "
            "time and the MSE (a run that never gets there counts as infinitely slow). Each law's Pareto front is the "
            "best median it reaches with no more effort; c2's benefit is 1 − bst's front / smc-st's, the median over ",
            "log-spaced efforts both fronts reach, with the 5-95 % range over bootstrap resamples of the starts; bst's "
            "front lies beyond smc-st's (or behind it) when that whole range is above ",
            margin,
            " (below −",
            margin,
            "), on it otherwise.",
        )
    ]
    if not ef.runs:
        return out + [P("Not run: needs smc-st and bst in the study."), verdict_table(ef.verdicts)]
    rows = []
    for (e, o), b in ef.benefits.items():
        rows.append(
            [
                ef.short[o],
                ef.short[e],
                _pct(None if b is None else b[0]),
                "—" if b is None else (_pct(b[1]), " to ", _pct(b[2])),
                ef.positions.get((e, o), "—"),
            ]
        )
    out += [
        T(["objective", "at equal", "c2's benefit", "5-95 % over resampled starts", "bst's front"], rows),
        *_baselines(ef),
        verdict_table(ef.verdicts),
    ]
    out += _fragile(ef)
    out += _surge(ef)
    out += _mismatch(ef)
    if image is not None:
        out.append(image)
    return out


def _baselines(ef) -> list:
    """bst's front against each linear baseline's, by the same rule as against smc-st's."""
    if not ef.baselines:
        return []
    g = ef.grid
    knobs = {
        "lqr": ("r in ", joined(g.lqr_rs), " 1/N² (Q held)"),
        "linear": ("k/phi in ", joined(g.linear_poles), " 1/s"),
    }
    sweeps = []
    for i, n in enumerate(ef.baselines):
        sweeps += ["; " if i else "", Code(n), " over ", *knobs[n]]
    rows = []
    for (n, e, o), b in ef.baseline_benefits.items():
        rows.append(
            [
                Code(n),
                ef.short[o],
                ef.short[e],
                _pct(None if b is None else b[0]),
                "—" if b is None else (_pct(b[1]), " to ", _pct(b[2])),
                ef.baseline_positions.get((n, e, o), "—"),
            ]
        )
    return [
        P(
            "Against the linear baselines (docs/method.md 4.5), each over the one knob that moves its effort "
            "monotonically, from the same starts and horizon: ",
            *sweeps,
            ". bst's benefit is 1 − bst's front / the baseline's, read as c2's above; outside: the fronts do not "
            "overlap, or one never gets there (lqr has no sliding surface, and its slow cart poles keep |e1| out of "
            "the band within the horizon). bst's front spans its whole grid, the baseline's only its knob.",
        ),
        T(["baseline", "objective", "at equal", "bst's benefit", "5-95 % over resampled starts", "bst's front"], rows),
    ]


def _fragile(ef) -> list:
    """smc-st along alpha at the study's omega: each objective from the paper's x(0) beside its median and range."""
    alpha, omega, _ = ef.gains
    pts = sorted((p for p in ef.points_of("smc-st") if p.omega == omega), key=lambda p: p.alpha)
    if not pts:
        return []

    def one(x, o):
        x = None if x is None or not math.isfinite(x) else x  # infinitely slow: never got there, or fell
        return n_(x) if o == "mse" else t_(x, "never")

    def cell(p, o):
        return (one(p.own[o], o), " / ", one(p.median[o], o), " (", one(p.low[o], o), "-", one(p.high[o], o), ")")

    rows = [[Number(p.alpha, "g")] + [cell(p, o) for o in ef.objectives] for p in pts]
    return [
        P(
            "How fragile one start is: ",
            Code("smc-st"),
            " at omega = ",
            Number(omega, "g"),
            " along alpha, each objective from the paper's x(0) beside its median (and range) over the starts. The "
            "reach time counts until |e1| stays in a band, so a small overshoot that stays in or leaves it moves the "
            "number by a swing of the reference: one start makes a knife-edge of it, the median over starts does not.",
        ),
        T(["alpha"] + [f"{lab}: x(0) / median (range)" for lab in ef.objectives.values()], rows),
    ]


def _surge(ef) -> list:
    alpha, omega, c2 = ef.gains
    rows = []
    for s, (a, b) in ef.surge.items():
        k = ef.kick.get(s)
        rows.append(
            [
                ("(", Number(s[0], "g"), ", ", Number(s[1], "g"), ")"),
                "—" if k is None else (Number(k[0], ".4g"), " / ", Number(k[1], ".4g")),
                n_(a),
                n_(b),
            ]
        )
    if not rows:
        return []
    return [
        P(
            "The paper's \"less surge\" (Fig. 8), at the study's gains (alpha = ",
            Number(alpha, "g"),
            ", omega = ",
            Number(omega, "g"),
            ", c2 = ",
            Number(c2, "g"),
            "). At t = 0 the two laws differ by exactly c2 s(0)/b(θ(0)): the c2 s term adds its kick where s is "
            "largest, so from the paper's x(0) bst's peak |u| is larger by construction. Past the kick, once s first "
            "changes sign, the force left beyond the feedforward is what the reaching and the twisting cost:",
        ),
        T(
            [
                "start (θ0, θ̇0)",
                "u(0) of bst − smc-st's (N): measured / c2 s(0)/b(θ0)",
                "smc-st: max |u − u_ff| past the kick (N)",
                "bst: the same (N)",
            ],
            rows,
        ),
    ]


def _mismatch(ef) -> list:
    mm = ef.mismatch
    if not mm:
        return []
    c2s = sorted({r.c2 for r in mm})
    plants = []
    for r in mm:
        if r.plant not in plants:
            plants.append(r.plant)
    rows = []
    for p in plants:
        rs = {r.c2: r for r in mm if r.plant == p}
        r0 = next(iter(rs.values()))
        cells = []
        for c in c2s:
            r = rs.get(c)
            if r is None:
                cells.append("—")
            elif r.fell is not None:
                cells.append(("fell at ", Number(r.fell, "g", "s")))
            else:
                cells.append(("tracks" if r.tracks else "no", " (", n_(r.steady_state_error), ")"))
        rows.append([p, Number(r0.loop_gain, ".3g"), Number(r0.kappa, ".3g"), Number(r0.bound, ".3g")] + cells)
    m, length = ef.study_model
    return [
        P(
            "What c2 s is for. It is the linear term of Moreno's generalized super-twisting algorithm, which adds a "
            "term in s beside |s|^(1/2) sign(s) so that a perturbation growing linearly (like δ|s|) is dominated away "
            "from the surface; the super-twisting terms, sublinear in |s|, dominate it only near s = 0. A pole of "
            "another mass or length than the model's (m = ",
            Number(m, "g", "kg"),
            ", L = ",
            Number(length, "g", "m"),
            ") leaves exactly such perturbations: with g = b/b_model the loop gain the model leaves and κ the gravity "
            "gain its cancellation misses (d(f − g f_model)/dθ at the upright, g_grav b (m − m_model) for Eq. 2.2), "
            "s' = −g (c2 s + w) + (1 − g) c1 s + [κ − (1 − g) c1²] e1 + (terms in the reference). The linear term "
            "dominates the s-channel's growth (1 − g) c1 |s| where c2 >= c1 (1/g − 1), and keeps the linear part of "
            "(e1, s) Hurwitz (trace −g (c1 + c2), determinant g c1 c2 − κ) where c2 > κ/(g c1): the bound is the "
            "larger (",
            Code("analysis.backstepping.linear_term_bound"),
            "; sufficient, not necessary, since w does part of the work). ",
            Code("bst"),
            " over c2 on mismatched plants, ",
            t_(ef.mismatch_horizon),
            " s runs from the paper's x(0); a run tracks when it meets ",
            Code("make sweep"),
            "'s criteria (",
            ef.tracks,
            "). Each cell: tracks or not (steady max |e1| in rad); c2 = 0 is super-twisting SMC:",
        ),
        T(
            ["plant", "g", "κ (1/s²)", "bound on c2"] + [text("c2 = ", Number(c, "g")) for c in c2s],
            rows,
        ),
    ]


def parameters(ctx: Context) -> list:
    ef = ctx.findings["effort"]
    g = ef.grid
    return [
        [
            "equal effort (section 6.5)",
            text(
                "alpha ",
                joined(g.alphas),
                " x omega ",
                joined(g.omegas),
                "; bst also x c2 ",
                joined(g.c2s),
                "; lqr over r ",
                joined(g.lqr_rs),
                ", linear over k/phi ",
                joined(g.linear_poles),
                "; ",
                Number(len(ef.starts)),
                " starts; ",
                Number(ef.horizon, "g", "s"),
                "; fronts compared within ",
                Number(ef.margin, ".0%"),
                "; mismatch: bst at c2 ",
                joined(g.mismatch_c2s),
                " on ",
                Number(len({r.plant for r in ef.mismatch})),
                " plants, ",
                Number(ef.mismatch_horizon, "g", "s"),
            ),
            "—",
            "study.analyses.effort: GRID (FULL: make effort)",
        ]
    ]
