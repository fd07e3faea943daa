"""Figures of "Beyond the paper" (report section 6): matplotlib, Agg backend. Erratum 6, the matched
disturbance, equal effort and the cart on a rail here; chattering, lag and sampling in `outputs.lag_figures`.

One function per figure, `f(path, *, findings, ...)`: it draws the numbers an analysis' findings
already hold (`study.analyses`: measurements and theory predictions) and writes it in the study's
figure formats (`style.save`, atomic). Labels read the values they name (the reach band, the
trailing-mean window, the rail). Nothing here computes a verdict or feeds back into a
simulation. One colour and marker per controller: `outputs.palette`; what the figures share:
`outputs.plotting`.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from stc_mujoco.analysis import backstepping
from stc_mujoco.analysis.verdicts import band_text
from stc_mujoco.outputs import plotting as pl  # sets matplotlib's backend and style (style.setup) on import
from stc_mujoco.outputs.palette import color, marker

# --- correction 1: erratum 6 at gains that fail 4 c1 c2 > 1 ------------------------------------


def erratum6(path, *, findings, band: float) -> None:
    """Left: |e1(t)| of the bst family at the study's gains and at gains that fail 4 c1 c2 > 1, with the cascade;
    right: V2(t)/V2(0) of the printed law at the failing gains from starts inside the certified region (falling)
    and from one outside it (rising first), each beside the ideal loop (`backstepping.cascade`, dotted)."""
    fig, ax = pl.new_figure(1, 2, (13.0, 4.8))
    drawn = False
    for r in findings.table():
        tr = r.trace
        if not tr or len(tr.get("t", ())) == 0:
            continue
        ls = "--" if r.product <= 1 else "-"
        lab = f"{r.law}, c1 = {r.c1:g}, c2 = {r.c2:g} (4 c1 c2 = {r.product:.3g})"
        ax[0, 0].plot(tr["t"], np.maximum(np.abs(tr["e"]), 1e-12), ls, color=color(r.law), lw=1.1, label=lab)
        drawn = True
    for r in findings.table():
        if r.e0 is None or r.law != "bst-sign":
            continue
        t = np.linspace(0, r.horizon, 400)
        e1, _ = backstepping.cascade(r.e0, r.s0, t, c1=r.c1, c2=r.c2, k=r.k)
        ax[0, 0].plot(t, np.maximum(np.abs(e1), 1e-12), ":", color="black", lw=1.2, label=f"cascade at c1 = {r.c1:g}")
    if drawn:
        ax[0, 0].axhline(band, color="grey", lw=0.8, label=f"{band_text(findings.band_fraction)} ({band:.2g} rad)")
        ax[0, 0].set_yscale("log")
        ax[0, 0].set_ylim(1e-6, 1.0)
        ax[0, 0].set_xlabel("t (s)")
        ax[0, 0].set_ylabel("|e1| (rad, log)")
        pl.legend(ax[0, 0], fontsize=7, loc="lower left")
    else:
        pl.no_data(ax[0, 0])
    a = ax[0, 1]
    cert = [r for r in findings.certificate() if r.trace and len(r.trace.get("t", ())) and r.v0]
    shades = {"paper": "#1f4e79", "inside": "#4a90c2", "outside": "#c0392b"}
    for r in cert:
        tr = r.trace
        lab = f"{r.case}: ({r.theta0:.2g}, {r.theta_dot0:.2g}), k = {r.k:g}, V2(0) = {r.v0:.3g}"
        a.plot(tr["t"], tr["V"] / r.v0, "-", color=shades[r.case], lw=1.1, label=lab)
        t = np.linspace(0, r.horizon, 400)
        e1, s = backstepping.cascade(r.e0, r.s0, t, c1=r.c1, c2=r.c2, k=r.k)
        a.plot(t, 0.5 * (e1 * e1 + s * s) / r.v0, ":", color="black", lw=1.0)
    if cert:
        a.plot([], [], ":", color="black", label="ideal loop (the cascade)")
        a.axhline(1.0, color="grey", lw=0.8)
        a.set_yscale("log")
        a.set_ylim(1e-6, 2.0)
        a.set_xlabel("t (s)")
        a.set_ylabel("V2(t) / V2(0) (log)")
        c1, c2 = findings.gains
        a.set_title(f"bst-sign at c1 = {c1:g}, c2 = {c2:g}: inside V2 < k²/2 and outside it", fontsize=10)
        pl.legend(a, fontsize=7, loc="lower left")
    else:
        pl.no_data(a)
    pl.save_titled(fig, path, "Correction 1 (erratum 6): where 4 c1 c2 > 1 matters, and where it does not")


# --- analysis 3: matched disturbance against the gain conditions -------------------------------


def disturbance_boundary(path, *, findings) -> None:
    """Top left: the worst case's return gain per half-cycle against C (the return map's K(C), the measured
    gains) with C*, omega and the sufficient bounds; top right: |s'| at the crossings over time (smc-st,
    from the first start); bottom: steady |s| under the sine (benign) test, and under constant forces."""
    fig, ax = pl.new_figure(2, 2, (12.5, 9.0))
    b = findings.bounds
    bounds = {
        "C*": (b.exact, "-"),
        "omega": (b.necessary, "-."),
        "Moreno-Osorio": (b.moreno_osorio, "--"),
        "Levant": (b.levant, ":"),
    }
    a = ax[0, 0]
    if findings.k_curve:
        a.plot(*zip(*findings.k_curve), "-", color="black", lw=1.2, label="return map K(C)")
    starts = list(findings.starts)
    shapes = ("o", "s", "^", "v", "D")
    for r in findings.worst:
        if r.growth is not None and r.period == findings.worst_period:
            a.plot(
                [r.c],
                [r.growth],
                shapes[starts.index(r.start) % len(shapes)],
                color=color(r.law),
                ms=6,
                mfc="none" if r.law == "bst" else color(r.law),
            )
    for n in dict.fromkeys(r.law for r in findings.worst):
        a.plot([], [], "o", color=color(n), mfc="none" if n == "bst" else color(n), label=f"{n}: measured gain")
    for i, lab in enumerate(starts):
        a.plot([], [], shapes[i % len(shapes)], color="gray", label=f"from {lab}")
    for lab, (c, ls) in bounds.items():
        a.axvline(c, color="gray", ls=ls, lw=1.0, label=f"{lab}: C = {c:.4g}")
    a.axhline(1.0, color="gray", lw=0.6)
    a.set_xlabel("Lipschitz bound C of the worst perturbation rho' = C sign(s') (rad/s³)")
    a.set_ylabel("return gain per half-cycle |w1|/|w0|")
    pl.legend(a, fontsize=7, loc="upper left")
    a = ax[0, 1]
    first = starts[0] if starts else None
    mine = [r for r in findings.worst if r.law == "smc-st" and r.start == first and r.period == findings.worst_period]
    for i, r in enumerate(sorted(mine, key=lambda r: r.c)):
        t, w = r.series if r.series else ((), ())
        if len(t):
            shade = 0.1 + 0.8 * i / max(len(mine) - 1, 1)
            a.plot(
                t,
                w,
                ".-",
                ms=3,
                lw=0.8,
                color=(shade, 0.2, 1 - shade),
                label=f"C = {r.c:.3g}" + (" (fell)" if r.fell is not None else ""),
            )
    a.set_yscale("log") if a.get_lines() else pl.no_data(a)
    a.set_xlabel(f"time (s), smc-st from {first}")
    a.set_ylabel("|s'| at the crossings of s = 0 (rad/s²)")
    if a.get_lines():
        pl.legend(a, fontsize=7, loc="lower left")
    a = ax[1, 0]
    frequencies, c_grid = findings.frequencies, findings.c_grid
    for n in findings.boundary_laws:
        for fr, ls in zip(frequencies, ("-", "--", ":")):
            cur = findings.s_curves.get((n, fr))
            if cur and pl.has_positive(pl.floats(cur.s)):
                a.plot(c_grid, pl.floats(cur.s), ls, marker=marker(n), ms=3, color=color(n), label=f"{n}, {fr:g} Hz")
    for c, ls in bounds.values():
        a.axvline(c, color="gray", ls=ls, lw=1.0)
    a.set_xlabel("sine (benign, from the sliding set): C = b(0) a 2 pi f (rad/s³)")
    a.set_ylabel("steady |s| (rad/s; a run that fell is left out)")
    pl.loglog(a)
    pl.legend(a, fontsize=6.5, ncol=2, loc="upper left")
    a = ax[1, 1]
    forces = findings.forces
    for n in findings.boundary_laws:
        cur = findings.c_curves.get(n)
        if cur and pl.has_positive(pl.floats(cur.s)):
            a.plot(forces, pl.floats(cur.s), "-", marker=marker(n), color=color(n), label=n)
    a.axvline(findings.relay_bound, color="black", ls="--", lw=1.0, label=f"k / b(0) = {findings.relay_bound:.3g} N")
    a.plot(forces, findings.layer_offsets, ":", color=color("smc-sat"), lw=1.5, label="sat: phi b(0) d / k")
    a.set_xlabel("constant force on the cart (N)")
    a.set_ylabel(f"max |s| over the last {findings.constant_dwell:g} s of {findings.constant_horizon:g} s (rad/s)")
    pl.loglog(a)
    if a.get_xscale() == "log":
        a.set_xticks(list(forces), [f"{d:g}" for d in forces])
        a.xaxis.set_minor_formatter(NullFormatter())
    pl.legend(a, fontsize=7, loc="upper left")
    pl.save_titled(fig, path, "Analysis 3: the worst matched perturbation against C* and the gain conditions")


# --- analysis 4: equal effort -------------------------------------------------------------------


EFFORT_MARKS = {"smc-st": ".", "bst": "x"}  # many gain points each: light marks; the baselines take their own
EFFORT_POINTS = {"lqr": "over r", "linear": "over k/phi"}  # what a baseline's gain points sweep


def equal_effort(path, *, findings) -> None:
    """Rows 1-2: each objective (median over the starts) against each effort, smc-st's gain points and front,
    bst's (c2 > 0), and each linear baseline's that ran (lqr over r, linear over k/phi), one legend for the
    figure; row 3: the force past the reaching kick per start, and bst over c2 on the mismatched plants
    (plants tracked; the smallest c2 that tracks against the linear term's bound, `backstepping.linear_term_bound`)."""
    objectives, efforts = findings.objectives, findings.efforts
    fig, ax = pl.new_figure(3, len(objectives), (4.6 * len(objectives), 11.5))
    for row, (e, xlab) in enumerate(efforts.items()):
        for col, (o, lab) in enumerate(objectives.items()):
            a = ax[row, col]
            drawn = False
            for n in ("smc-st", "bst", *findings.baselines):
                mk = EFFORT_MARKS.get(n, marker(n))
                pts = [(p.effort[e], p.median[o]) for p in findings.points_of(n)]
                pts = [q for q in pts if np.isfinite(q[0]) and np.isfinite(q[1])]
                if pts:
                    a.plot(
                        *zip(*pts),
                        mk,
                        color=color(n),
                        alpha=0.45,
                        ms=5,
                        label=f"{n}: {EFFORT_POINTS.get(n, 'gain points')}",
                    )
                fr = list(findings.fronts.get((e, o), {}).get(n, []))
                if fr:
                    right = max(q[0] for q in pts) if pts else fr[-1][0]
                    fr.append((max(right, fr[-1][0]), fr[-1][1]))
                    ls = "--" if n in findings.baselines else "-"
                    a.step(*zip(*fr), ls, where="post", color=color(n), lw=1.6, label=f"{n}: front")
                    drawn = True
            b = findings.benefits.get((e, o))
            if b:
                title = f"c2's benefit {b[0]:+.1%} ({b[1]:+.1%} to {b[2]:+.1%})"
                vs = [(n, findings.baseline_benefits.get((n, e, o))) for n in findings.baselines]
                vs = [f"bst vs {n} {v[0]:+.0%}" for n, v in vs if v]
                a.set_title(title + ("\n" + ", ".join(vs) if vs else ""), fontsize=9)
            a.set_xlabel(xlab)
            a.set_ylabel(f"{lab}, median")
            if not drawn:
                pl.no_data(a)
            else:
                if e == "peak":  # the kick spreads peak |u| over a decade; the RMS force stays within a factor 2
                    a.set_xscale("log")
                    a.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
                    a.xaxis.set_major_formatter(ScalarFormatter())
                    a.xaxis.set_minor_formatter(NullFormatter())
                if o == "mse":
                    a.set_yscale("log")
    handles = {}
    for a in ax[:2].flat:  # one legend of every law drawn, whichever panel drew it
        for h, lab in zip(*a.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncols=4, fontsize=8)
    a = ax[2, 0]
    starts = [k for k, v in findings.surge.items() if v[0] is not None and v[1] is not None]
    if starts:
        x = np.arange(len(starts))
        for i, n in enumerate(("smc-st", "bst")):
            a.bar(x + (i - 0.5) * 0.38, [findings.surge[k][i] for k in starts], 0.38, color=color(n), label=n)
        a.set_xticks(x, [f"({th:g}, {thd:g})" for th, thd in starts], fontsize=7, rotation=20)
        a.set_xlabel("initial state (θ0 rad, θ̇0 rad/s)")
        a.set_ylabel("max |u - u_ff| after s first changes sign (N)")
        alpha, omega, c2 = findings.gains
        a.set_title(f"past the kick: alpha = {alpha:g}, omega = {omega:g}, c2 = {c2:g}", fontsize=9)
        pl.legend(a, fontsize=7)
    else:
        pl.no_data(a)
    mm = findings.mismatch
    a, b = ax[2, 1], ax[2, 2]
    if mm:
        c2s = sorted({r.c2 for r in mm})
        plants = sorted({r.plant for r in mm})
        a.plot(
            c2s,
            [sum(1 for r in mm if r.c2 == c and r.tracks) for c in c2s],
            "-",
            marker=marker("bst"),
            color=color("bst"),
        )
        a.axhline(len(plants), color="grey", lw=0.8)
        a.set_xlabel("c2 of bst (1/s); c2 = 0 is smc-st")
        a.set_ylabel(f"mismatched plants tracked (of {len(plants)})")
        a.set_title("bst over c2 on the mismatched plants", fontsize=9)
        top = max(c2s)
        for p in plants:
            rs = [r for r in mm if r.plant == p]
            ok = [r.c2 for r in rs if r.tracks]
            bound = rs[0].bound
            if ok:
                b.plot(bound, min(ok), "o", color=color("bst"), ms=5)
            else:
                b.plot(bound, top * 1.08, "x", color="black", ms=6)
        lim = max(top, max(r.bound for r in mm)) * 1.15
        b.plot([0, lim], [0, lim], ":", color="black", lw=1.0, label="c2 = the bound")
        b.plot([], [], "o", color=color("bst"), label="the smallest c2 that tracks")
        b.plot([], [], "x", color="black", label="none of the grid tracks")
        b.set_xlim(-0.5, lim)
        b.set_ylim(-0.5, lim)
        b.set_xlabel("the plant's bound max(c1 (1/g - 1), κ/(g c1)) on c2 (1/s)")
        b.set_ylabel("c2 (1/s)")
        pl.legend(b, fontsize=7, loc="upper left")
    else:
        pl.no_data(a)
        pl.no_data(b)
    pl.save_titled(
        fig, path, "Analysis 4: equal effort over a set of initial states, the surge, and c2 on mismatched plants"
    )


# --- the cart on a rail -----------------------------------------------------------------------


def cart_rail(path, *, rail_traces, free_traces, rail: float, fell: dict) -> None:
    """Left: cart position with end stops at +-rail, every controller, until the pole falls (x marks);
    middle: the pole angle on the rail, to +-pi/2; right: the same controllers with no rail (the
    study's runs), the rail as a band."""
    fig, ax = pl.new_figure(1, 3, (15.5, 4.8), width_ratios=[1.0, 1.0, 1.2])
    a, b = ax[0, 0], ax[0, 1]
    for n, tr in rail_traces.items():
        if not tr or len(tr.get("t", ())) == 0:
            continue
        a.plot(tr["t"], tr["cart_x"], color=color(n), lw=1.1, label=n)
        b.plot(tr["t"], tr["theta"], color=color(n), lw=1.1, label=n)
        if fell.get(n) is not None:
            a.plot(tr["t"][-1], tr["cart_x"][-1], "x", color=color(n), ms=7)
            b.plot(tr["t"][-1], tr["theta"][-1], "x", color=color(n), ms=7)
    for y in (-rail, rail):
        a.axhline(y, color="black", lw=2.0)
    for y in (-math.pi / 2, math.pi / 2):
        b.axhline(y, color="black", lw=1.0, ls="--")
    a.set_xlabel("t (s)")
    a.set_ylabel("cart position x (m)")
    a.set_ylim(-1.6 * rail, 1.6 * rail)
    a.set_title(f"with end stops at ±{rail:g} m (x: the pole falls)", fontsize=10)
    b.set_xlabel("t (s)")
    b.set_ylabel("pole angle θ (rad); falls at ±π/2")
    b.set_title("the pole on the rail", fontsize=10)
    pl.legend(a, fontsize=7, ncol=2, loc="upper right")
    c = ax[0, 2]
    for n, tr in free_traces.items():
        if tr is None or len(tr) == 0:
            continue
        pl.plot_series(c, tr["t"], tr["cart_x"], color=color(n), lw=1.0, label=n)
    c.axhspan(-rail, rail, color="#cccccc", alpha=0.6, label=f"the ±{rail:g} m rail")
    c.set_xlabel("t (s)")
    c.set_ylabel("cart position x (m)")
    c.set_title("no rail (the study's runs)", fontsize=10)
    pl.legend(c, fontsize=7, ncol=2, loc="lower left")
    pl.save_titled(
        fig, path, f"The cart: every controller on a rail of ±{rail:g} m, and the travel it would need without one"
    )
