"""Figures of "Beyond the paper" on chattering, actuator lag and sampling (report section 6): matplotlib, Agg
backend.

One function per figure, `f(path, *, findings)`: the steady chattering of every controller (correction
3), the chattering behind an actuator lag (analysis 1) and the accuracy under sampling (analysis 2). Each
draws the numbers an analysis' findings already hold (`study.analyses`: measurements and theory
predictions) and writes it in the study's figure formats (`style.save`, atomic). Nothing here computes a
verdict or feeds back into a simulation. One colour and marker per controller: `outputs.palette`; what
the figures share: `outputs.plotting`.
"""

from __future__ import annotations

import numpy as np

from stc_mujoco.outputs import plotting as pl  # sets matplotlib's backend and style (style.setup) on import
from stc_mujoco.outputs import style
from stc_mujoco.outputs.palette import color, marker
from stc_mujoco.outputs.textio import tol

# --- correction 3: steady chattering of every controller -------------------------------------


def steady_chattering(path, *, findings) -> None:
    """Every controller's steady TV of u and ripple (log bars), and against the control period super-twisting's
    and a boundary layer's TV (flat) beside their RMS above the trailing mean (growing), with the feedforward's."""
    rows = list(findings.ranking)
    fig, ax = pl.new_figure(1, 3, (16.5, 4.8), width_ratios=[1.0, 1.0, 1.1])
    if not rows:
        for a in ax[0]:
            pl.no_data(a)
    else:
        names = [r.name for r in rows]
        y = np.arange(len(rows))
        for a, vals, lab in (
            (ax[0, 0], [r.tv for r in rows], "total variation of u per second (N/s)"),
            (
                ax[0, 1],
                [np.nan if r.ripple is None else max(r.ripple, 1e-9) for r in rows],
                f"ripple: RMS of u - u_ff above its {findings.hf_window * 1e3:g} ms mean (N)",
            ),
        ):
            a.barh(y, vals, color=[color(n) for n in names])
            a.set_yticks(y, names)
            a.invert_yaxis()
            a.set_xscale("log")
            a.set_xlabel(lab)
            for yi, v in zip(y, vals):
                if np.isfinite(v):
                    a.text(v, yi, f" {v:.2g}", va="center", fontsize=8)
        if findings.floor:
            ax[0, 0].axvline(findings.floor, color="black", ls="--", lw=1.0, label="ideal feedforward alone")
        if findings.z_tv_predicted:
            ax[0, 0].axvline(findings.z_tv_predicted, color="black", ls=":", lw=1.0, label="omega / b(0): z alone")
        # upper right: the rows run from the least TV down, so the bars are shortest there (at the lower
        # right the legend covered the longest bars' labels)
        pl.legend(ax[0, 0], loc="upper right", fontsize=8)
        if findings.hf_floor:
            ax[0, 1].axvline(
                findings.hf_floor, color="black", ls="--", lw=1.0, label="the feedforward's own RMS above the mean"
            )
            pl.legend(ax[0, 1], loc="upper right", fontsize=8)
    a = ax[0, 2]
    periods = sorted({r.period for r in findings.periods})
    if periods:
        b = a.twinx()
        for n in sorted({r.law for r in findings.periods}):
            pts = [r for r in findings.periods if r.law == n]
            h = [r.period * 1e3 for r in pts]
            a.plot(h, pl.floats([r.tv for r in pts]), "-", marker=marker(n), color=color(n), label=f"{n}: TV of u")
            b.plot(
                h,
                pl.floats([r.hf for r in pts]),
                "--",
                marker=marker(n),
                color=color(n),
                mfc="none",
                label=f"{n}: RMS above the mean",
            )
        floor = {r.period: r.hf_floor for r in findings.periods}
        b.plot(
            [p * 1e3 for p in periods],
            pl.floats([floor[p] for p in periods]),
            ":",
            color="black",
            label="feedforward alone",
        )
        for x in (a, b):
            x.set_xscale("log")
            x.set_yscale("log")
        tv = [r.tv for r in findings.periods if r.tv]
        if tv:
            a.set_ylim(min(tv) / 3, max(tv) * 3)
        a.set_xlabel("control period h (ms)")
        a.set_ylabel("steady TV of u (N/s): solid")
        b.set_ylabel("steady RMS of u above its mean (N): dashed")
        lines = a.get_legend_handles_labels()
        more = b.get_legend_handles_labels()
        a.legend(lines[0] + more[0], lines[1] + more[1], fontsize=7, loc="center left")
        a.set_title(f"against the control period (last {findings.sweep_window:g} s of the sweep's runs)", fontsize=10)
    else:
        pl.no_data(a)
    pl.save_titled(
        fig,
        path,
        f"Correction 3: chattering in the steady window (last {findings.window:g} s): ripple and total variation",
    )


# --- analysis 1: actuator lag -------------------------------------------------------------------


def lag_chattering(path, *, findings) -> None:
    """Left and middle: the first harmonics of s and of the applied force against tau (smc-st, bst; rings at the
    coarser period), beside the describing function with the lagged cancellation and the hold (lines) and the
    earlier loop model (dotted), and sign(s)'s force swing; right: sign(s)'s swing against h at the largest tau,
    beside its scaling and the range of the sampled loop's exact orbits."""
    fig, ax = pl.new_figure(1, 3, (14.0, 5.0))
    taus = np.array(findings.taus)
    fine, coarse = findings.periods[0], findings.periods[-1]
    for a, key, attr, lab in (
        (ax[0, 0], "s_h1", "amplitude", "s, first harmonic (rad/s)"),
        (ax[0, 1], "u_h1", "force_amplitude", "applied force, first harmonic (N)"),
    ):
        for n in ("smc-st", "bst"):
            if n not in findings.laws:
                continue
            for period, mfc in ((fine, color(n)), (coarse, "none")):
                y = pl.floats(getattr(findings.series(n, period), key))
                if pl.has_positive(y):
                    a.plot(
                        taus * 1e3,
                        y,
                        "none",
                        marker=marker(n),
                        mfc=mfc,
                        ms=6,
                        color=color(n),
                        label=f"{n}, h = {period * 1e3:g} ms" if a is ax[0, 0] else None,
                    )
                pred = [findings.predictions.get((n, t, period)) for t in taus]
                y = pl.floats([getattr(o, attr) if o else None for o in pred])
                if pl.has_positive(y):
                    a.plot(
                        taus * 1e3,
                        y,
                        "-" if period == fine else "--",
                        color=color(n),
                        lw=1.2,
                        label=f"{n}: balance, h = {period * 1e3:g} ms" if a is ax[0, 0] else None,
                    )
            old = [findings.earlier.get((n, t)) for t in taus]
            y = pl.floats([getattr(o, attr) if o else None for o in old])
            if pl.has_positive(y):
                a.plot(
                    taus * 1e3,
                    y,
                    ":",
                    color=color(n),
                    lw=1.5,
                    label=f"{n}: earlier model (no lagged cancellation, no hold)" if a is ax[0, 0] else None,
                )
        a.set_xlabel("actuator lag tau (ms)")
        a.set_ylabel(lab)
        pl.loglog(a)
    if "smc-sign" in findings.laws:
        y = pl.floats(findings.series("smc-sign", fine).u_osc)
        if pl.has_positive(y):
            ax[0, 1].plot(
                taus * 1e3,
                y,
                "-",
                marker=marker("smc-sign"),
                ms=4,
                color=color("smc-sign"),
                label=f"smc-sign: swing, h = {fine * 1e3:g} ms",
            )
            pl.legend(ax[0, 1], fontsize=7)
    a = ax[0, 2]
    sw = findings.swing
    if sw:
        h = np.array([w.period for w in sw]) * 1e3
        a.fill_between(
            h,
            [w.orbit_low for w in sw],
            [w.orbit_high for w in sw],
            color="#dddddd",
            label="exact orbits of the sampled loop",
        )
        a.plot(h, [w.typical for w in sw], "--", color="black", lw=1.2, label="(k/b) sqrt(3h/(2 tau))")
        a.plot(h, [w.largest for w in sw], ":", color="black", lw=1.2, label="(k/b) sqrt(3h/tau)")
        y = pl.floats([w.swing for w in sw])
        if pl.has_positive(y):
            a.plot(h, y, "-", marker=marker("smc-sign"), color=color("smc-sign"), label="smc-sign, measured")
        pl.legend(a, fontsize=7)
    else:
        a.text(0.5, 0.5, pl.NO_DATA, transform=a.transAxes, ha="center")
    a.set_xlabel(f"control period h (ms), tau = {findings.swing_tau * 1e3:g} ms")
    a.set_ylabel("sign(s): force swing, half peak-to-peak (N)")
    pl.loglog(a)
    handles, labels = ax[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(handles)), fontsize=8)
    pl.save_titled(
        fig, path, "Analysis 1: super-twisting behind an actuator lag against the describing function; sign(s)'s swing"
    )


# --- analysis 2: accuracy under sampling ------------------------------------------------------


def _coincide(a: np.ndarray, b: np.ndarray, rtol: float = 1e-6) -> bool:
    """Whether two curves lie on each other (equal within `rtol` where both are drawn): within 1 % they
    are one line on a log plot spanning decades, and the second one is drawn hollow over the first."""
    both = np.isfinite(a) & np.isfinite(b)
    return bool(both.any()) and bool(np.allclose(a[both], b[both], rtol=rtol, atol=0.0))


def sampling_accuracy(path, *, findings) -> None:
    """Left: steady |s| against the control period per law from the reference, with h and h^2 guides and
    s_tol; middle: the super-twisting laws in every case (from the reference, from the paper's x(0),
    perturbed); right: the largest V2 growth rate of the bst family."""
    fig, ax = pl.new_figure(1, 3, (14.0, 5.0))
    h = np.array(findings.periods)
    ms = h * 1e3
    s_tol = findings.s_tol
    ref = findings.cases[0]
    styles = dict(zip(findings.cases, ("-", "--", ":")))
    drawn: dict = {}  # axes -> [(law, y)] drawn on it: a law whose curve is another's is drawn hollow over it

    def draw(a, n, y) -> None:
        same = next(((m, v) for m, v in drawn.get(a, ()) if _coincide(v, y, 1e-2)), None)
        drawn.setdefault(a, []).append((n, y))
        if same is not None:
            same = f"{'=' if _coincide(same[1], y) else '≈'} {same[0]}"  # "= smc-sat", "≈ smc-st"
        kw = {
            "color": color(n),
            "label": n if same is None else f"{n} ({same})",
            "markeredgecolor": style.edge_color(n),
        }
        if same is None:
            a.plot(ms, y, "-", marker=marker(n), ms=4, lw=1.6 if style.is_pale(n) else 1.2, **kw)
        else:  # on `same`: a hollow, larger marker on a dashed line, named in the legend
            kw["markeredgecolor"] = color(n) if not style.is_pale(n) else style.edge_color(n)
            a.plot(ms, y, ls=(0, (4, 3)), marker=marker(n), ms=9, mfc="none", mew=1.4, **kw)

    for (n, case), r in findings.by_case.items():
        y = pl.floats(r.s_amp)
        if not pl.has_positive(y):
            continue
        if case == ref:
            draw(ax[0, 0], n, y)
            v = pl.floats(r.v2_rate)
            if pl.has_positive(v):
                draw(ax[0, 2], n, v)
        if n in ("smc-st", "bst"):
            ax[0, 1].plot(ms, y, styles[case], marker=marker(n), ms=4, color=color(n), label=f"{n}, {case}")
    vals = [v for r in findings.by_case.values() for v in r.s_amp if v]
    if vals:
        y0 = 0.2 * float(np.min(vals))  # the guides run below the data
        guide = {"color": "black", "lw": 1.4}
        ax[0, 0].plot(ms, y0 * (h / h[0]), ls=(0, (6, 3)), label="∝ h", **guide)
        ax[0, 0].plot(ms, y0 * (h / h[0]) ** 2, ls=(0, (1, 2)), label="∝ h²", **guide)
    for a in (ax[0, 0], ax[0, 1]):
        a.axhline(
            s_tol, color="#555555", lw=2.5, alpha=0.35, label=f"Table 7's |s| < {tol(s_tol)}" if a is ax[0, 0] else None
        )
    for a, lab in (
        (ax[0, 0], f"steady |s| (rad/s), {ref}"),
        (ax[0, 1], "steady |s| (rad/s), super-twisting, every case"),
        (ax[0, 2], "largest growth rate of V2, dV2/dt (rad²/s³), steady"),
    ):
        a.set_xlabel("control period h (ms)")
        a.set_ylabel(lab)
        pl.loglog(a)
    if ax[0, 1].get_legend_handles_labels()[0]:
        ax[0, 1].legend(loc="upper left", fontsize=7)
    pl.legend(ax[0, 2], fontsize=8)
    handles, labels = ax[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(7, len(handles)), fontsize=8)
    pl.save_titled(fig, path, "Analysis 2: accuracy against the control period, from two initial states and perturbed")
