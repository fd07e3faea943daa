"""The study's figures of every controller it ran, one small panel each (`controllers_*.png`).

Thirteen lines in one axes cover each other (a chattering law's band hides the rest, one law's kick
sets the scale for all); one panel per controller, on a shared time axis, shows each at its own
scale with the number that scale hides under its title. Units as in `outputs.figures`.
"""

from __future__ import annotations

import math

import numpy as np

from stc_mujoco.outputs import plotting as pl  # sets matplotlib's backend and style (style.setup) on import
from stc_mujoco.outputs.textio import tol

COLUMNS = 3
WIDTH = 11.0  # inches, the figure
ROW = 1.9  # inches, one row of panels


def _grid(traces, *, sharey: bool):
    """A figure with one panel per trace of `traces` in at most `COLUMNS` columns sharing t; the panels in
    order, titled with the controller, the grid's unused cells hidden."""
    names = list(traces)
    cols = max(1, min(COLUMNS, len(names)))  # two controllers: two panels, not a row of three
    rows = max(1, math.ceil(len(names) / cols))
    fig, ax = pl.new_figure(rows, cols, (WIDTH * max(cols, 2) / COLUMNS, ROW * rows + 0.5), sharex=True, sharey=sharey)
    flat = list(ax.ravel())
    for a in flat[len(names) :]:
        a.set_visible(False)
    for i, a in enumerate(flat[: len(names)]):
        a.set_title(pl.run_label(names[i]), loc="left", fontsize=8.5)
        if i + cols >= len(names):  # the lowest panel of its column shows the time axis
            a.xaxis.set_tick_params(labelbottom=True)
            a.set_xlabel(pl.T_LABEL)
    return fig, list(zip(names, flat))


def _note(a, tr, text: str) -> None:
    """`text` (and where the run fell) under the panel's title, above the data it would cover inside."""
    fell = f"; fell at {tr.fell:g} s" if tr.fell is not None else ""
    a.set_title(f"{a.get_title(loc='left')}\n{text}{fell}", loc="left", fontsize=8.5)


def control_comparison(path, *, traces, peaks) -> None:
    """u(t), the applied force, of each controller over the whole run; under the title its peak |u| (`peaks`,
    N: the runs' `u_max` metric; None: not measured)."""
    fig, panels = _grid(traces, sharey=False)
    for name, a in panels:
        tr = traces[name]
        if pl.empty(a, tr):
            continue
        pl.line(a, name, tr["t"], tr["u_applied"], alone=True, linewidth=0.8)
        peak = peaks.get(name)
        _note(a, tr, "peak |u| not measured" if peak is None else f"peak |u| {peak:.3g} N")
        if a.get_subplotspec().is_first_col():
            a.set_ylabel(pl.U_LABEL)
    pl.save(fig, path)


def surfaces_comparison(path, *, traces, s_tol, sliding_times) -> None:
    """|s(t)| of each controller with a sliding variable, on one log scale: the band |s| = s_tol dotted,
    the time from which |s| stays inside it dashed and under the title."""
    fig, panels = _grid(traces, sharey=True)
    top = 10.0  # rad/s; above it where a run that fell grew further (every panel shares the scale)
    for tr in traces.values():
        s = np.abs(np.asarray(tr["s"], dtype=float)) if len(tr) else np.array([])
        s = s[np.isfinite(s)]
        if s.size:
            top = max(top, 10 ** math.ceil(math.log10(3 * float(s.max()))))
    for name, a in panels:
        tr = traces[name]
        if pl.empty(a, tr):
            continue
        pl.line(a, name, tr["t"], tr["s"], alone=True, linewidth=0.8, log=True)
        a.axhline(s_tol, **pl.BAND, label=f"|s| = {tol(s_tol)}")
        ts = sliding_times.get(name)
        if ts is not None:
            a.axvline(ts, **pl.MARK, label=f"from then on |s| < {tol(s_tol)}")
        _note(a, tr, f"|s| < {tol(s_tol)} from {ts:.3g} s on" if ts is not None else f"never stays below {tol(s_tol)}")
        if a.get_subplotspec().is_first_col():
            a.set_ylabel(pl.S_LABEL)
        a.set_ylim(1e-9, top)
    pl.figure_legend(fig, [a for _, a in panels], loc="outside lower center", ncol=2, fontsize=8)
    pl.save(fig, path)
