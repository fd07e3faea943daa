"""Figures of the study: matplotlib with the non-interactive Agg backend.

One function per figure, each `f(path, *, data...)`: it reads finished traces
(`stc_mujoco.analysis.trace.Trace`) or arrays and writes the figure with `style.save`
(the formats, resolution and title of `style.using`, set per figure by the study:
`study.run._task_figure`). Nothing here feeds back into a simulation. Import this module
only where figures are drawn (it loads matplotlib). Units: t in s, theta (x1) in rad,
theta_dot (x2) in rad/s, u in N, s in rad/s, cart x in m.

Every controller is drawn as `style.line_style` says (the one palette: colour, line style
and a marker of its own, markers at staggered times so that curves on top of each other
stay distinguishable); a figure of one controller draws its lines without markers. Titles
are not drawn here: the plan's title of each figure is (`--no-titles` drops it).
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from stc_mujoco.outputs import palette, style
from stc_mujoco.outputs import plotting as pl  # sets matplotlib's backend and style (style.setup) on import
from stc_mujoco.outputs.textio import tol

# --- Fig. 2 ------------------------------------------------------------------------------------


def phase_portrait(path, *, starts, theta, theta_dot, level_sets) -> None:
    """Open-loop orbits: MuJoCo (K, n) arrays as solid lines, analytical level sets dashed."""
    fig, ax = pl.new_figure(1, 1, (10.5, 5.2))
    ax = ax[0, 0]
    cmap = matplotlib.colormaps["viridis"]
    for i, (th0, thd0) in enumerate(starts):
        color = cmap(i / max(1, len(starts) - 1) * 0.9)
        ax.plot(
            theta[i],
            theta_dot[i],
            color=color,
            linewidth=2.4,
            alpha=0.55,
            label=f"MuJoCo from θ0 = {th0:g} rad, θ̇0 = {thd0:g} rad/s",
        )
        if level_sets[i] is not None:
            ax.plot(
                *level_sets[i],
                color="black",
                linestyle="--",
                linewidth=0.9,
                label="analytical orbit (energy and momentum conserved)" if i == 0 else None,
            )
        ax.plot([th0], [thd0], "o", color=color, markersize=4)
    ax.plot([math.pi], [0.0], "k+", markersize=10, markeredgewidth=1.5, label="hanging equilibrium θ = π")
    ax.plot([0.0, 2 * math.pi], [0.0, 0.0], "kx", markersize=7, label="upright θ = 0, 2π (unstable)")
    ax.set_xlabel("θ (rad), from upright")
    ax.set_ylabel("θ̇ (rad/s)")
    ax.set_xticks([0, math.pi / 2, math.pi, 3 * math.pi / 2, 2 * math.pi], ["0", "π/2", "π", "3π/2", "2π"])
    ax.set_title("u = 0; MuJoCo solid, the analytical orbits dashed", loc="left", fontsize=9.5)
    pl.legend(ax, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    pl.save(fig, path)


# --- Figs. 3-5: feedback linearization --------------------------------------------------------


def fl_states(path, *, trace) -> None:
    """Fig. 3: x1, x2 against the reference, and u."""
    fig, ax = pl.new_figure(3, 1, (8.0, 7.0), sharex=True)
    t = trace["t"]
    if not pl.empty(ax[0, 0], trace):
        pl.line(ax[0, 0], "fl", t, trace["theta"], alone=True, label="x1 = θ")
        pl.plot_series(ax[0, 0], t, trace["theta_ref"], **pl.REF)
        pl.line(ax[1, 0], "fl", t, trace["theta_dot"], alone=True, label="x2 = θ̇")
        pl.plot_series(ax[1, 0], t, trace["theta_dot_ref"], **pl.REF_DOT)
        pl.line(ax[2, 0], "fl", t, trace["u_applied"], alone=True, label="u (applied)")
    pl.fell_title(ax[0, 0], trace)
    for a, lab in zip(ax[:, 0], (pl.X1_LABEL, pl.X2_LABEL, pl.U_LABEL)):
        a.set_ylabel(lab)
        pl.legend(a, loc="upper right")
    ax[2, 0].set_xlabel(pl.T_LABEL)
    pl.save(fig, path)


def fl_error_x1(path, *, trace, band, band_fraction, reach_time) -> None:
    """Fig. 4: e1(t) linear, and |e1| on a log scale with the reach band and the reach time."""
    fig, ax = pl.new_figure(2, 1, (8.0, 5.8), sharex=True)
    t = trace["t"]
    if not pl.empty(ax[0, 0], trace):
        pl.line(ax[0, 0], "fl", t, trace["e"], alone=True, label="e1")
        pl.line(ax[1, 0], "fl", t, trace["e"], alone=True, log=True, label="|e1|")
        ax[1, 0].axhline(band, **pl.BAND, label=pl.band_label(band, band_fraction))
        if reach_time is not None:
            for a in ax[:, 0]:
                a.axvline(reach_time, **pl.MARK, label=f"inside the band from {reach_time:.3g} s")
    pl.fell_title(ax[0, 0], trace)
    ax[0, 0].set_ylabel(pl.E1_LABEL)
    ax[1, 0].set_ylabel("|e1| (rad, log)")
    ax[1, 0].set_xlabel(pl.T_LABEL)
    for a in ax[:, 0]:
        pl.legend(a, loc="upper right")
    pl.save(fig, path)


def fl_errors(path, *, trace) -> None:
    """Fig. 5: tracking errors of x1 and x2."""
    fig, ax = pl.new_figure(2, 1, (8.0, 5.5), sharex=True)
    t = trace["t"]
    if not pl.empty(ax[0, 0], trace):
        pl.line(ax[0, 0], "fl", t, trace["e"], alone=True, label="e1 = x1 − x_d")
        pl.line(ax[1, 0], "fl", t, trace["theta_dot"] - trace["theta_dot_ref"], alone=True, label="e2 = x2 − x_d'")
    pl.fell_title(ax[0, 0], trace)
    ax[0, 0].set_ylabel(pl.E1_LABEL)
    ax[1, 0].set_ylabel(pl.E2_LABEL)
    ax[1, 0].set_xlabel(pl.T_LABEL)
    for a in ax[:, 0]:
        pl.legend(a, loc="upper right")
    pl.save(fig, path)


# --- Table 3, Figs. 6-7: the Table 2 laws -----------------------------------------------------


def laws_grid(path, *, traces, s_tol) -> None:
    """Table 3: one row per law, u(t) left and |s(t)| (log) right."""
    n = len(traces)
    fig, ax = pl.new_figure(n, 2, (10.5, 1.75 * n + 0.8), sharex=True)
    for row, (name, tr) in enumerate(traces.items()):
        au, asl = ax[row, 0], ax[row, 1]
        if not pl.empty(au, tr):
            pl.line(au, name, tr["t"], tr["u_applied"], alone=True, linewidth=0.8)
            pl.line(asl, name, tr["t"], tr["s"], alone=True, linewidth=0.8, log=True)
        asl.axhline(s_tol, **pl.BAND)
        au.set_ylabel(pl.U_LABEL)
        asl.set_ylabel("|s| (rad/s)")
        au.set_title(pl.run_label(name, tr), loc="left", fontsize=9.5)
        asl.set_title(f"|s|, dotted: {tol(s_tol)} (the surface band)", loc="left", fontsize=9.5)
        asl.set_ylim(1e-9, 10)
    ax[-1, 0].set_xlabel(pl.T_LABEL)
    ax[-1, 1].set_xlabel(pl.T_LABEL)
    pl.save(fig, path)


def _early(traces, key: str = "theta", fraction: float = 0.02) -> float:
    """The end of the transient: the first time after which every run's |`key` - ref| stays
    below `fraction` of the reference amplitude, rounded up to 0.5 s (at least 1 s, at most
    the run). Where the laws differ before they all lie on the reference."""
    ref_key = {"theta": "theta_ref", "theta_dot": "theta_dot_ref"}[key]
    end, horizon = 1.0, 0.0
    for tr in traces.values():
        if len(tr) == 0:
            continue
        t = tr["t"]
        horizon = max(horizon, float(t[-1]))
        amp = float(np.max(np.abs(tr[ref_key]))) or 1.0
        off = np.nonzero(np.abs(tr[key] - tr[ref_key]) > fraction * amp)[0]
        if len(off):
            end = max(end, float(t[min(off[-1] + 1, len(t) - 1)]))
    end = math.ceil(end * 2) / 2
    return min(end, horizon) if horizon > 0 else end


def _zoom_mosaic(size):
    fig = Figure(figsize=size, layout="constrained")
    axd = fig.subplot_mosaic([["all", "zoom"], ["low", "low"]], width_ratios=[1.7, 1.0])
    return fig, axd


def laws_x1(path, *, traces, band, band_fraction) -> None:
    """Fig. 6: x1 of every law against the reference, whole run and a zoom on the transient
    (where the laws differ: after it they all lie on the reference), and |e1| on a log
    scale (where they differ at every time)."""
    fig, axd = _zoom_mosaic((11.5, 7.0))
    early = _early(traces, "theta")
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        pl.line(axd["all"], name, tr["t"], tr["theta"], label=pl.run_label(name, tr))
        w = tr["t"] <= early
        pl.line(axd["zoom"], name, tr["t"][w], tr["theta"][w])
        pl.line(axd["low"], name, tr["t"], tr["e"], linewidth=0.9, log=True)
    ref = pl.longest(traces)
    if ref is not None:
        pl.plot_series(axd["all"], ref["t"], ref["theta_ref"], **pl.REF)
        w = ref["t"] <= early
        axd["zoom"].plot(ref["t"][w], ref["theta_ref"][w], **pl.REF)
        axd["all"].axvspan(0, early, **pl.ZOOM_SHADE)
    axd["low"].axhline(band, **pl.BAND, label=pl.band_label(band, band_fraction))
    axd["all"].set_title("whole run (shaded: the zoom on the right)", loc="left", fontsize=9.5)
    axd["zoom"].set_title(f"first {early:g} s", loc="left", fontsize=9.5)
    axd["low"].set_title("|e1| on a log scale: where the laws differ after the transient", loc="left", fontsize=9.5)
    for k in ("all", "zoom"):
        axd[k].set_ylabel(pl.X1_LABEL)
        axd[k].set_xlabel(pl.T_LABEL)
    axd["low"].set_ylabel("|e1| (rad, log)")
    axd["low"].set_xlabel(pl.T_LABEL)
    axd["low"].set_ylim(1e-9, 1)
    pl.fell_marks(axd["low"], traces)
    pl.figure_legend(fig, [axd["all"], axd["low"]], loc="outside lower center", ncol=4)
    pl.save(fig, path)


def laws_x2(path, *, traces, zoom=(10.0, 10.05)) -> None:
    """Fig. 7: x2 of every law against x_d', whole run and the transient, and a zoom of
    sign(s) against the others (its zig-zag every control period)."""
    fig, axd = _zoom_mosaic((11.5, 7.0))
    early = _early(traces, "theta")  # x1's transient: sign(s)'s x2 chatters about x_d' to the end
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        pl.line(axd["all"], name, tr["t"], tr["theta_dot"], label=pl.run_label(name, tr))
        w = tr["t"] <= early
        pl.line(axd["zoom"], name, tr["t"][w], tr["theta_dot"][w])
        w = pl.window(tr, *zoom)
        if w.any():
            sign = name == "smc-sign"
            st = style.line_style(name, linewidth=1.4 if sign else 0.9, markers=sign)
            if sign:
                st.update(markevery=1, marker=".", markersize=4)
            axd["low"].plot(tr["t"][w], tr["theta_dot"][w], **st)
    ref = pl.longest(traces)
    if ref is not None:
        pl.plot_series(axd["all"], ref["t"], ref["theta_dot_ref"], **pl.REF_DOT)
        w = ref["t"] <= early
        axd["zoom"].plot(ref["t"][w], ref["theta_dot_ref"][w], **pl.REF_DOT)
        w = pl.window(ref, *zoom)
        if w.any():
            axd["low"].plot(ref["t"][w], ref["theta_dot_ref"][w], **{**pl.REF_DOT, "label": None})
    axd["all"].axvspan(*zoom, **{**pl.ZOOM_SHADE, "alpha": 0.45})
    axd["all"].axvspan(0, early, **pl.ZOOM_SHADE)
    axd["all"].set_title("whole run (shaded: the two zooms)", loc="left", fontsize=9.5)
    axd["zoom"].set_title(f"first {early:g} s", loc="left", fontsize=9.5)
    axd["low"].set_title(
        f"zoom on t = {zoom[0]:g} to {zoom[1]:g} s: sign(s) (smc-sign, a dot per control sample) zig-zags every "
        "control period; the other laws lie on the reference",
        loc="left",
        fontsize=9.5,
    )
    for a in axd.values():
        a.set_ylabel(pl.X2_LABEL)
        a.set_xlabel(pl.T_LABEL)
    pl.figure_legend(fig, [axd["all"]], loc="outside lower center", ncol=4)
    pl.save(fig, path)


# --- Figs. 8-9, 13: backstepping super-twisting -----------------------------------------------


def bst_control(path, *, trace, zoom=2.0) -> None:
    """Fig. 8: u(t) of backstepping super-twisting, whole run and the first `zoom` seconds."""
    fig, ax = pl.new_figure(2, 1, (8.0, 5.5))
    if not pl.empty(ax[0, 0], trace):
        t, u = trace["t"], trace["u_applied"]
        pl.line(ax[0, 0], "bst", t, u, alone=True, label="u")
        w = t <= zoom
        pl.line(ax[1, 0], "bst", t[w], u[w], alone=True, label=f"u, first {zoom:g} s")
    pl.fell_title(ax[0, 0], trace)
    for a in ax[:, 0]:
        a.set_ylabel(pl.U_LABEL)
        a.set_xlabel(pl.T_LABEL)
        pl.legend(a, loc="upper right")
    pl.save(fig, path)


def _surfaces(path, traces, s_tol, sliding_times) -> None:
    fig, ax = pl.new_figure(1, 1, (8.0, 4.6))
    ax = ax[0, 0]
    several = sum(1 for tr in traces.values() if len(tr)) > 1
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        pl.line(ax, name, tr["t"], tr["s"], alone=not several, linewidth=0.9, log=True, label=pl.run_label(name, tr))
        ts = sliding_times.get(name)
        if ts is not None:
            ax.axvline(
                ts,
                color=palette.color(name),
                linestyle="--",
                linewidth=1.1,
                label=f"{name}: |s| < {tol(s_tol)} from {ts:.3g} s on",
            )
    ax.axhline(s_tol, **pl.BAND, label=f"|s| = {tol(s_tol)}")
    ax.set_ylim(1e-9, 10)
    ax.set_xlabel(pl.T_LABEL)
    ax.set_ylabel(pl.S_LABEL)
    pl.legend(ax, loc="upper right")
    pl.save(fig, path)


def bst_surface(path, *, traces, s_tol, sliding_times) -> None:
    """Fig. 9: |s(t)| of backstepping super-twisting with the 1e-4 band."""
    _surfaces(path, traces, s_tol, sliding_times)


def surfaces_comparison(path, *, traces, s_tol, sliding_times) -> None:
    """Fig. 13: |s(t)| of super-twisting SMC and backstepping super-twisting."""
    _surfaces(path, traces, s_tol, sliding_times)


# --- Figs. 10-12: the three headline controllers ----------------------------------------------


def tracking_comparison(path, *, traces, zoom=6.0) -> None:
    """Fig. 10: x1 of each controller against x_d; whole run, and the first `zoom` seconds."""
    fig, ax = pl.new_figure(2, 1, (8.5, 6.2))
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        for a, w in ((ax[0, 0], slice(None)), (ax[1, 0], tr["t"] <= zoom)):
            pl.line(a, name, tr["t"][w], tr["theta"][w], linewidth=1.5, label=pl.run_label(name, tr))
    ref = pl.longest(traces)
    if ref is not None:
        pl.plot_series(ax[0, 0], ref["t"], ref["theta_ref"], **pl.REF)
        w = ref["t"] <= zoom
        ax[1, 0].plot(ref["t"][w], ref["theta_ref"][w], **pl.REF)
        start = f"x(0) = [{ref['theta'][0]:.3g}, {ref['theta_dot'][0]:.3g}]"
        ax[0, 0].set_title(f"whole run from {start}", loc="left", fontsize=9.5)
    ax[1, 0].set_title(
        f"first {zoom:g} s" if ref is None or ref["t"][-1] > zoom else "the same", loc="left", fontsize=9.5
    )
    for a in ax[:, 0]:
        a.set_ylabel(pl.X1_LABEL)
        a.set_xlabel(pl.T_LABEL)
    # below the zoom's data, in a band of its own (in the whole run's upper right it covered the data
    # near t = 14 s)
    y0, y1 = ax[1, 0].get_ylim()
    ax[1, 0].set_ylim(y0 - 0.3 * (y1 - y0), y1)
    pl.legend(ax[1, 0], loc="lower center", ncol=2, fontsize=8)
    pl.save(fig, path)


def phase_plane_comparison(path, *, traces) -> None:
    """Fig. 11: (x1, x2) trajectories and the reference orbit (x_d, x_d')."""
    fig, ax = pl.new_figure(1, 2, (10.0, 4.8))
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        for a in ax[0]:
            pl.curve(a, name, tr["theta"], tr["theta_dot"], label=pl.run_label(name, tr))
        ax[0, 0].plot(tr["theta"][:1], tr["theta_dot"][:1], "o", color="black", markersize=4)
    ref = pl.longest(traces)
    if ref is not None:
        for a in ax[0]:
            a.plot(ref["theta_ref"], ref["theta_dot_ref"], **pl.REF)
        amp = float(np.max(np.abs(ref["theta_ref"]))) * 1.6 or 0.2
        ampd = float(np.max(np.abs(ref["theta_dot_ref"]))) * 1.6 or 0.2
        ax[0, 1].set_xlim(-amp, amp)
        ax[0, 1].set_ylim(-ampd, ampd)
    ax[0, 0].set_title("whole run (start: black dot)", loc="left", fontsize=9.5)
    ax[0, 1].set_title("zoom on the reference orbit", loc="left", fontsize=9.5)
    for a in ax[0]:
        a.set_xlabel(pl.X1_LABEL)
        a.set_ylabel(pl.X2_LABEL)
    pl.legend(ax[0, 0], loc="lower left", fontsize=7.5)
    pl.save(fig, path)


def error_comparison(path, *, traces, band, band_fraction) -> None:
    """Fig. 12: e1(t) linear (first 6 s) and |e1| on a log scale with the reach band."""
    fig, ax = pl.new_figure(2, 1, (8.5, 6.2))
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        w = tr["t"] <= 6.0
        pl.line(ax[0, 0], name, tr["t"][w], tr["e"][w], linewidth=1.4, label=pl.run_label(name, tr))
        pl.line(ax[1, 0], name, tr["t"], tr["e"], linewidth=0.9, log=True)
    ax[1, 0].axhline(band, **pl.BAND, label=pl.band_label(band, band_fraction))
    ax[0, 0].set_title("first 6 s", loc="left", fontsize=9.5)
    ax[0, 0].set_ylabel(pl.E1_LABEL)
    ax[1, 0].set_ylabel("|e1| (rad, log)")
    ax[1, 0].set_ylim(1e-9, 1)
    for a in ax[:, 0]:
        a.set_xlabel(pl.T_LABEL)
        pl.legend(a, loc="upper right")
    pl.fell_marks(ax[1, 0], traces)
    pl.save(fig, path)


# --- beyond the paper ---------------------------------------------------------------------------


def control_period_sweep(path, *, periods, horizon, steady_window, metrics) -> None:
    """Chattering (total variation of u per second), MSE and steady-state error against the
    control period; `metrics[name]` is a list of metric dicts (None = not run), one per period.
    Markers only: the periods are discrete, a line would imply values between them."""
    fig, ax = pl.new_figure(1, 3, (12.0, 4.6))
    ms = np.array(periods) * 1e3
    panels = (
        ("chattering_tv", "total variation of u per second (N/s)", True),
        ("mse", "MSE of e1 (rad², whole run)", False),
        ("steady_state_error", f"max |e1| over the last {steady_window:g} s (rad)", True),
    )
    drawn = {key: False for key, _, _ in panels}
    offsets = style.dodge(metrics)
    for name, rows in metrics.items():
        for a, (key, _, _) in zip(ax[0], panels):
            y = np.array(
                [np.nan if (r is None or r.get(key) is None or r.get("fell") is not None) else r[key] for r in rows],
                dtype=float,
            )
            style.plot_dodged(a, ms, y, offsets[name], **style.marker_style(name), label=pl.run_label(name))
            drawn[key] |= bool(np.any(np.isfinite(y) & (y > 0)))
    for a, (key, lab, log) in zip(ax[0], panels):
        a.set_xscale("log")
        if not drawn[key]:
            a.text(
                0.5,
                0.5,
                "no value: every run fell or\nthe metric never happened",
                transform=a.transAxes,
                ha="center",
                va="center",
            )
        elif log:
            a.set_yscale("log")
        a.set_xlabel("control period (ms)")
        a.set_ylabel(lab)
        a.set_xticks(ms, [f"{x:g}" for x in ms])
        a.xaxis.set_minor_locator(NullLocator())
        a.set_xlim(ms.min() / 1.6, ms.max() * 1.6)
    handles, labels = ax[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncol=len(handles),
            title=f"{horizon:g} s runs on MuJoCo at each control period",
            title_fontsize=8.5,
        )
    pl.save(fig, path)


def cart_travel(path, *, traces) -> None:
    """Cart position of every controller, and max |x| as bars."""
    fig, ax = pl.new_figure(1, 2, (12.0, 4.8), width_ratios=[1.6, 1.0])
    names, travel = [], []
    for name, tr in traces.items():
        if len(tr) == 0:
            continue
        pl.line(ax[0, 0], name, tr["t"], tr["cart_x"], linewidth=1.0, label=name)
        names.append(name)
        travel.append(float(np.max(np.abs(tr["cart_x"]))))
    ax[0, 0].set_xlabel(pl.T_LABEL)
    ax[0, 0].set_ylabel("cart position x (m)")
    pl.legend(ax[0, 0], loc="lower left", ncol=2, fontsize=7.5)
    y = np.arange(len(names))
    ax[0, 1].barh(
        y,
        travel,
        color=[palette.color(n) for n in names],
        edgecolor=[style.edge_color(n) for n in names],
        linewidth=0.8,
    )
    ax[0, 1].set_yticks(y, names)
    ax[0, 1].invert_yaxis()
    for yi, v in zip(y, travel):
        ax[0, 1].text(v, yi, f" {v:.1f} m", va="center", fontsize=8)
    ax[0, 1].set_xlabel("max |x| (m), from the start at x = 0")
    ax[0, 1].set_xlim(0, max(travel + [1.0]) * 1.25)
    ax[0, 1].set_title("the cart, which the paper's model leaves out", loc="left", fontsize=9.5)
    pl.save(fig, path)
