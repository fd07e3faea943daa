"""The figures of a sweep under `figures/`: MSE heatmaps and fall maps over two grid axes,
line plots along one axis, scatters of random points. Drawn from the stored rows; nothing
here feeds back into a simulation.

Every figure is written by `outputs.style.save` in the formats of the sweep's
`FigureOptions` (`--format`, `--dpi`, `--no-titles`), and every controller is drawn in its
palette colour and marker (`style.marker_style`), as in the study's figures and the
recordings. Heatmaps mark the nominal cell (a dashed box) and explain their marks in a
legend; line plots draw markers only (the swept values are discrete: a line would imply
values between them), spread sideways so that equal values of two controllers stay visible.
Axis values read as in summary.md (`labels.value_text`): delays in control periods with
their milliseconds, no force limit as "no limit".
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from stc_mujoco.analysis.criteria import tracks
from stc_mujoco.outputs import palette, style
from stc_mujoco.sweeps.labels import axis_label, order_key, value_text

NOMINAL_BOX = {"fill": False, "linestyle": "--", "linewidth": 1.6, "edgecolor": "black"}
FELL_MARK = {
    "marker": "X",
    "markersize": 7,
    "markerfacecolor": "white",
    "markeredgecolor": "black",
    "markeredgewidth": 0.9,
    "linestyle": "none",
}
TRACK_MARK = {"marker": "o", "markersize": 3.8, "color": "black", "linestyle": "none"}
MAX_TICKS = 12  # tick labels on a heatmap axis; more values get every k-th label


def _ordered(axis) -> list:
    """Swept values in display order: numbers ascending (none = no limit last), names as given."""
    if axis.categorical:
        return list(axis.values)
    return sorted(axis.values, key=order_key)


def _short(axis) -> str:
    return axis.label.split(" (")[0].replace(".", "_")


def _panels(n: int):
    from matplotlib.figure import Figure  # matplotlib: loaded only where a figure is drawn

    ncols = min(4, n)
    nrows = math.ceil(n / ncols)
    fig = Figure(figsize=(3.4 * ncols + 1.4, 3.0 * nrows + 1.1), layout="constrained")
    axs = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axs.flat[n:]:
        ax.set_visible(False)
    return fig, list(axs.flat[:n])


def _last_row(n: int, col: int) -> int:
    """The lowest row of `_panels(n)` that has a panel in column `col`."""
    ncols = min(4, n)
    return (n - 1 - col) // ncols


def _panel_title(ax, name: str) -> None:
    """The controller's name over its panel, after its marker in its palette colour."""
    ax.set_title(f"     {name}", loc="left", fontsize=10)
    ax.plot(
        [0.025], [1.045], transform=ax.transAxes, clip_on=False, **style.marker_style(name, size=7), label="_nolegend_"
    )


def write_figures(directory: Path, plan, rows: list[dict], options: style.FigureOptions | None = None) -> list[Path]:
    """Heatmaps (MSE, falls) per pair of grid axes, line plots for one axis, scatters for random
    points; every file written (per figure, its formats in order, the primary one first)."""
    style.setup()
    options = options or style.DEFAULT
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    axes = list(plan.axes)
    th = plan.tracks
    out = []
    by_ctrl = {c: [r for r in rows if r["controller"] == c] for c in plan.controllers}
    if plan.sampling == "grid" and len(axes) == 1:
        out += _lines(directory, plan, axes[0], by_ctrl, th, options)
    pairs = [(a, b) for i, a in enumerate(axes) for b in axes[i + 1 :]]
    for a, b in pairs:
        if plan.sampling == "grid":
            out += _heatmaps(directory, plan, a, b, by_ctrl, th, options)
        elif not (a.categorical or b.categorical):
            out += _scatter(directory, plan, a, b, by_ctrl, th, options)
    if plan.sampling == "random" and len(axes) == 1 and not axes[0].categorical:
        out += _scatter(directory, plan, axes[0], None, by_ctrl, th, options)
    return out


def _cells(rows, a, b, xs, ys, th):
    """(median MSE of runs that did not fall, fraction that fell, every run tracks), each (len(ys), len(xs))."""
    mse = np.full((len(ys), len(xs)), np.nan)
    fell = np.full((len(ys), len(xs)), np.nan)
    good = np.zeros((len(ys), len(xs)), bool)
    groups = {}
    for r in rows:
        groups.setdefault((r[a.column], r[b.column]), []).append(r)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            g = groups.get((x, y), [])
            if not g:
                continue
            ok = [r["mse"] for r in g if r["fell"] is None and r["mse"] is not None]
            mse[i, j] = np.median(ok) if ok else np.nan
            fell[i, j] = sum(r["fell"] is not None for r in g) / len(g)
            good[i, j] = all(tracks(r, th) for r in g)
    return mse, fell, good


def _ticks(values, axis, plan, *, two_lines: bool) -> tuple[list[int], list[str]]:
    """Positions and labels of a heatmap axis: every value up to MAX_TICKS, else every k-th
    (the nominal always labelled)."""
    n = len(values)
    k = max(1, math.ceil(n / MAX_TICKS))
    keep = [i for i in range(n) if i % k == 0 or values[i] == axis.nominal]
    sep = "\n" if two_lines else " "
    return keep, [value_text(values[i], axis, plan.study.control_dt, sep=sep) for i in keep]


def _nominal_box(ax, a, b, xs, ys):
    """A dashed box round the nominal cell (or the nominal row or column when only one axis
    sweeps its nominal), black on a white casing (seen on every colour); None if neither does."""
    from matplotlib.patches import Rectangle  # matplotlib: loaded only where a figure is drawn

    jx = xs.index(a.nominal) if a.nominal in xs else None
    iy = ys.index(b.nominal) if b.nominal in ys else None
    if jx is None and iy is None:
        return None
    x0, w = (jx - 0.5, 1) if jx is not None else (-0.5, len(xs))
    y0, h = (iy - 0.5, 1) if iy is not None else (-0.5, len(ys))
    casing = {**NOMINAL_BOX, "edgecolor": "white", "linestyle": "-", "linewidth": 3.4}
    ax.add_patch(Rectangle((x0, y0), w, h, **casing, zorder=4, clip_on=False))
    box = Rectangle((x0, y0), w, h, **NOMINAL_BOX, zorder=4.1, clip_on=False)
    ax.add_patch(box)
    return box


def _heatmaps(directory, plan, a, b, by_ctrl, th, options) -> list[Path]:
    import matplotlib  # matplotlib: loaded only where a figure is drawn
    from matplotlib.colors import LogNorm
    from matplotlib.lines import Line2D  # matplotlib: loaded only where a figure is drawn
    from matplotlib.patches import Patch, Rectangle

    xs, ys = _ordered(a), _ordered(b)
    cells = {c: _cells(rows, a, b, xs, ys, th) for c, rows in by_ctrl.items()}
    finite = np.concatenate([m[np.isfinite(m) & (m > 0)] for m, _, _ in cells.values()] or [np.array([])])
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size else None
    long_x = any(len(value_text(v, a, plan.study.control_dt)) > 5 for v in xs) or len(xs) > 8
    two_lines = a.path == "perturbation.delay"
    others = " and the other axes" if len(plan.axes) > 2 else ""
    viridis = matplotlib.colormaps["viridis"].with_extremes(bad="#D9D9D9")
    reds = matplotlib.colormaps["Reds"]
    paths = []
    for kind in ("mse", "falls"):
        fig, axs = _panels(len(by_ctrl))
        image = None
        nominal = False
        for ax, (name, (mse, fell, good)) in zip(axs, cells.items()):
            if kind == "mse":
                image = ax.imshow(
                    np.where(mse > 0, mse, np.nan), origin="lower", aspect="auto", cmap=viridis, norm=norm
                )
                yy, xx = np.nonzero(fell > 0)
                ax.plot(xx, yy, **FELL_MARK)
            else:
                image = ax.imshow(fell, origin="lower", aspect="auto", cmap=reds, vmin=0, vmax=1)
                yy, xx = np.nonzero(good)
                ax.plot(xx, yy, **TRACK_MARK)
            nominal |= _nominal_box(ax, a, b, xs, ys) is not None
            _panel_title(ax, name)
            pos, labels = _ticks(xs, a, plan, two_lines=two_lines)
            ax.set_xticks(pos, labels, rotation=45 if long_x and not two_lines else 0, fontsize=8)
            if long_x and not two_lines:
                for label in ax.get_xticklabels():
                    label.set_horizontalalignment("right")
                    label.set_rotation_mode("anchor")
            pos, labels = _ticks(ys, b, plan, two_lines=False)
            ax.set_yticks(pos, labels, fontsize=8)
            # the axis names once per row and column, on the outer panels (every panel keeps its values)
            col, row = ax.get_subplotspec().colspan.start, ax.get_subplotspec().rowspan.start
            if row == _last_row(len(by_ctrl), col):
                ax.set_xlabel(axis_label(a, plan.study.control_dt), fontsize=9)
            if col == 0:
                ax.set_ylabel(axis_label(b, plan.study.control_dt), fontsize=9)
            ax.grid(False)
        if image is not None and (kind == "falls" or norm is not None):
            bar = fig.colorbar(image, ax=axs, shrink=0.85, aspect=25)
            bar.set_label(
                "median MSE (rad²)\nof the runs that did not fall"
                if kind == "mse"
                else "fraction of the runs that fell"
            )
        if kind == "mse":
            handles = [
                Line2D([], [], **FELL_MARK, label="some run fell (colour: the MSE of the others)"),
                Patch(facecolor="#D9D9D9", edgecolor="#777777", label="every run fell: no MSE"),
            ]
            title = f"{plan.name}: median MSE over the repeats{others}"
        else:
            handles = [
                Patch(facecolor=reds(1.0), edgecolor="#777777", label="fell (every run; paler: some of them)"),
                Patch(facecolor=reds(0.0), edgecolor="#777777", label="did not fall, but some run does not track"),
                Line2D([], [], **TRACK_MARK, label="every run tracks"),
            ]
            title = f"{plan.name}: where each controller falls, stands, tracks{others}"
        if nominal:
            handles.append(Rectangle((0, 0), 1, 1, **NOMINAL_BOX, label="nominal (the base study's value)"))
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8.5)
        paths += style.save(fig, directory / f"{kind}_{_short(a)}_{_short(b)}.png", options, title=title)
    return paths


def _lines(directory, plan, a, by_ctrl, th, options) -> list[Path]:
    from matplotlib.figure import Figure  # matplotlib: loaded only where a figure is drawn

    xs = _ordered(a)
    scale = _scale(xs, a)
    pos = list(range(len(xs))) if scale == "index" else list(xs)
    fig = Figure(figsize=(8.5, 6.8), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    offsets = style.dodge(by_ctrl, spread=min(12.0, 2.5 * len(by_ctrl)))
    drawn = []
    for name, rows in by_ctrl.items():
        med, rate = [], []
        for v in xs:
            g = [r for r in rows if r[a.column] == v]
            ok = [r["mse"] for r in g if r["fell"] is None and r["mse"] is not None]
            med.append(np.median(ok) if ok else np.nan)
            rate.append(sum(tracks(r, th) for r in g) / len(g) if g else np.nan)
        drawn += med
        style.plot_dodged(ax1, pos, med, offsets[name], **style.marker_style(name), label=name)
        style.plot_dodged(ax2, pos, rate, offsets[name], **style.marker_style(name))
    if a.nominal in xs:
        for ax in (ax1, ax2):
            ax.axvline(pos[xs.index(a.nominal)], color=palette.NEUTRAL, linestyle=":", linewidth=1.2, zorder=0)
    _log_scale(ax1, drawn)
    ax1.set_ylabel("median MSE (rad²), runs that did not fall")
    ax2.set_ylabel("success rate (runs that track)")
    ax2.set_ylim(-0.05, 1.05)
    notes = (["dotted: nominal"] if a.nominal in xs else []) + (["values evenly spaced"] if scale == "index" else [])
    ax2.set_xlabel(axis_label(a, plan.study.control_dt) + "".join(f"; {n}" for n in notes))
    if scale == "log":
        ax2.set_xscale("log")
    if scale != "linear" or len(xs) <= 12:
        two = a.path == "perturbation.delay"
        ax2.set_xticks(pos, [value_text(v, a, plan.study.control_dt, sep="\n" if two else " ") for v in xs])
        ax2.xaxis.set_minor_locator(_null())
    fig.legend(loc="outside lower center", ncol=min(6, len(by_ctrl)), fontsize=8)
    title = f"{plan.name}: along {axis_label(a, plan.study.control_dt)}, a marker per swept value and controller"
    return style.save(fig, directory / f"line_{_short(a)}.png", options, title=title)


def _log_scale(ax, values) -> None:
    """A log y axis where some value is positive and finite; otherwise (every run fell, or every
    MSE is exactly 0) a linear axis that says so, since a log axis has nothing to place."""
    if any(v is not None and np.isfinite(v) and v > 0 for v in values):
        ax.set_yscale("log")
        return
    fell = all(v is None or not np.isfinite(v) for v in values)
    text = "every run fell: no MSE to plot" if fell else "every MSE is 0: nothing to place on a log axis"
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=10)
    ax.set_yticks([])


def _scale(xs, axis) -> str:
    """How a line plot places the swept values: "log" (positive numbers spanning more than 20x),
    "linear" (numbers about evenly spaced), else "index" (names, none, or uneven numbers such
    as delays 0, 2, 5, 10, 80: evenly spaced, each labelled)."""
    if axis.categorical or None in xs or len(xs) < 2:
        return "index"
    if all(v > 0 for v in xs) and max(xs) / min(xs) > 20:
        return "log"
    gaps = np.diff(np.asarray(xs, dtype=float))
    return "linear" if gaps.min() > 0 and gaps.max() <= 4 * gaps.min() else "index"  # no ratio: gaps of 1e-308


def _plain_log(axis) -> None:
    """A log axis labelled at 1, 2, 5 times the powers of ten, as plain numbers (0.2, not
    2x10^-1), without the crowded labels of its minor ticks."""
    from matplotlib.ticker import (  # matplotlib: loaded only where a figure is drawn
        FuncFormatter,
        LogLocator,
        NullFormatter,
    )

    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
    axis.set_minor_formatter(NullFormatter())


def _null():
    from matplotlib.ticker import NullLocator  # matplotlib: loaded only where a figure is drawn

    return NullLocator()


def _scatter(directory, plan, a, b, by_ctrl, th, options) -> list[Path]:
    from matplotlib.colors import LogNorm  # matplotlib: loaded only where a figure is drawn
    from matplotlib.lines import Line2D

    fig, axs = _panels(len(by_ctrl))
    good = [r["mse"] for rows in by_ctrl.values() for r in rows if r["fell"] is None and r["mse"]]
    norm = LogNorm(vmin=min(good), vmax=max(good)) if good else None
    image = None
    for ax, (name, rows) in zip(axs, by_ctrl.items()):
        x = [r[a.column] for r in rows]
        y = [r[b.column] if b is not None else r["mse"] for r in rows]
        up = [r["fell"] is None for r in rows]
        col = [r["mse"] if r["mse"] else np.nan for r in rows]
        xi = [v for v, u in zip(x, up) if u]
        if b is not None:
            image = ax.scatter(
                xi,
                [v for v, u in zip(y, up) if u],
                c=[v for v, u in zip(col, up) if u],
                s=14,
                cmap="viridis",
                norm=norm,
            )
            ax.plot([v for v, u in zip(x, up) if not u], [v for v, u in zip(y, up) if not u], **FELL_MARK)
            ax.set_ylabel(axis_label(b, plan.study.control_dt), fontsize=9)
        else:
            ax.plot(xi, [v for v, u in zip(y, up) if u], **style.marker_style(name, size=4))
            _log_scale(ax, [v for v, u in zip(y, up) if u])
            ax.set_ylabel("MSE (rad²)", fontsize=9)
        _panel_title(ax, name)
        ax.set_xlabel(axis_label(a, plan.study.control_dt), fontsize=9)
        if a.log:
            ax.set_xscale("log")
            _plain_log(ax.xaxis)
        if b is not None and b.log:
            ax.set_yscale("log")
        if ax.get_yscale() == "log":
            _plain_log(ax.yaxis)
    if image is not None and norm is not None:
        fig.colorbar(image, ax=axs, shrink=0.85, aspect=25, label="MSE (rad²)\nof the runs that did not fall")
    if b is not None:
        fig.legend(handles=[Line2D([], [], **FELL_MARK, label="fell")], loc="outside lower center", fontsize=8.5)
    name = f"scatter_{_short(a)}_{_short(b)}.png" if b is not None else f"scatter_{_short(a)}.png"
    title = f"{plan.name}: random points" + ("; the runs that did not fall" if b is None else "")
    return style.save(fig, directory / name, options, title=title)
