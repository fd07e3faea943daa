"""Figures: the options and `style.save` (every format, fonts embedded in PDF, text as paths in
SVG, the same bytes twice), one palette in every figure (the Line2D objects of real figures
before they are saved), titles on and off, the sweep figures and summary (markers only on
discrete sweeps, the nominal cell, the fall map's legend, delays in ms, the margins key, the
repeats warning), and `--format/--dpi/--no-titles` through the real command line."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PAPER, ROOT, main_cli

from stc_mujoco.analysis.trace import Trace
from stc_mujoco.outputs import figures, palette, panels, plotting, style
from stc_mujoco.study import plan as study_plan
from stc_mujoco.sweeps import labels, summary
from stc_mujoco.sweeps import plan as sweep_plan
from stc_mujoco.sweeps.figures import write_figures
from stc_mujoco.sweeps.store import read_rows

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == PNG_MAGIC
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def pdf_fonts(data: bytes) -> tuple[int, int, int]:
    """(font objects, embedded TrueType font files, Type 3 fonts) of a PDF, from its bytes."""
    return data.count(b"/Type /Font"), data.count(b"/FontFile2"), data.count(b"/Subtype /Type3")


@pytest.fixture
def captured(monkeypatch):
    """Every Figure passed to `style.save` (still saved), to inspect its artists."""
    figs = []
    real = style.save

    def save(fig, path, options=None, **kw):
        figs.append(fig)
        return real(fig, path, options, **kw)

    monkeypatch.setattr(style, "save", save)
    return figs


def trace(name: str, *, n: int = 2001, horizon: float = 20.0, lag: float = 1.0, fell=None) -> Trace:
    """A smooth synthetic run: theta converges to the reference with time constant `lag`."""
    t = np.linspace(0.0, horizon, n)
    ref = 0.1 * np.sin(t)
    ref_dot = 0.1 * np.cos(t)
    e = 0.2 * np.exp(-t / lag)
    sig = {
        "t": t,
        "theta": ref + e,
        "theta_dot": ref_dot - e / lag,
        "theta_ref": ref,
        "theta_dot_ref": ref_dot,
        "e": e,
        "s": e * 5 + 1e-6,
        "u": np.cos(t),
        "u_applied": np.cos(t),
        "cart_x": -t * lag,
        "cart_v": -np.full(n, lag),
    }
    return Trace(name, sig, fell=fell)


def lines_by_label(fig) -> dict:
    return {ln.get_label(): ln for ax in fig.axes for ln in ax.get_lines() if not ln.get_label().startswith("_")}


# --- options and save ---------------------------------------------------------------------------


def test_options_default_primary_suffix_and_paths():
    o = style.FigureOptions()
    assert (o.formats, o.dpi, o.titles, o.primary_suffix, o.is_default) == (("png",), 150, True, ".png", True)
    o = style.FigureOptions(formats=("pdf", "png", "pdf"), dpi=300, titles=False)
    assert o.formats == ("pdf", "png") and o.primary_suffix == ".pdf" and not o.is_default
    assert o.paths("out/fig10_tracking_comparison.png") == [
        Path("out/fig10_tracking_comparison.pdf"),
        Path("out/fig10_tracking_comparison.png"),
    ]
    assert o.paths("out/x") == o.paths("out/x.svg") == [Path("out/x.pdf"), Path("out/x.png")]
    assert o.primary("a/b.png") == Path("a/b.pdf")
    for bad in ({"formats": ("gif",)}, {"formats": ()}, {"dpi": 0}, {"dpi": 72.5}, {"dpi": True}):
        with pytest.raises(ValueError):
            style.FigureOptions(**bad)


def test_save_writes_every_format_with_fonts_embedded_and_same_bytes_twice(tmp_path):
    from matplotlib.figure import Figure

    def draw():
        fig = Figure(figsize=(4, 3), layout="constrained")
        ax = fig.subplots()
        ax.plot([0, 1, 2], [0, 1, 0], **style.line_style("bst"), label="θ̇ of bst")
        ax.legend()
        ax.set_xlabel("t (s)")
        return fig

    options = style.FigureOptions(formats=("pdf", "svg", "png"), dpi=80)
    written = style.save(draw(), tmp_path / "one.png", options, title="a title")
    assert written == [tmp_path / "one.pdf", tmp_path / "one.svg", tmp_path / "one.png"]
    pdf = (tmp_path / "one.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    fonts, embedded, type3 = pdf_fonts(pdf)
    assert fonts >= 1 and embedded >= 1 and type3 == 0  # TrueType embedded (pdf.fonttype 42), no Type 3
    svg = (tmp_path / "one.svg").read_text()
    assert "<svg" in svg and "<text" not in svg  # text drawn as paths
    assert png_size((tmp_path / "one.png").read_bytes()) == (320, 240)  # 4 x 3 in at 80 dpi
    assert not list(tmp_path.glob("*.tmp*")) and not list(tmp_path.glob(".*"))  # atomic: no leftovers
    again = style.save(draw(), tmp_path / "two", options, title="a title")
    for a, b in zip(written, again):
        assert a.read_bytes() == b.read_bytes(), a.suffix  # no dates, fixed SVG ids


def test_titles_come_from_the_caller_and_no_titles_drops_them(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    style.save(fig, tmp_path / "a", style.FigureOptions(), title="what is shown")
    assert fig._suptitle.get_text() == "what is shown"
    fig = Figure()
    style.save(fig, tmp_path / "b", style.FigureOptions(titles=False), title="what is shown")
    assert fig._suptitle is None
    fig = Figure()
    with style.using(style.FigureOptions(formats=("svg",)), title="from the context"):
        assert style.save(fig, tmp_path / "c.png") == [tmp_path / "c.svg"]
    assert fig._suptitle.get_text() == "from the context" and style.current() == style.DEFAULT


def test_plan_titles_state_what_is_shown_not_the_plant():
    for f in study_plan.FIGURES:
        assert "MuJoCo cart-pole" not in f.title, f.title
    src = Path(figures.__file__).read_text() + Path(plotting.__file__).read_text()
    assert "suptitle" not in src and not re.search(r'(?<!"")f?"Fig\. \d+:', src)  # no title baked in a drawing


# --- one palette ------------------------------------------------------------------------------------


def test_line_style_is_the_palette_with_dark_edges_for_pale_colours():
    for name in palette.CONTROLLERS:
        st = style.line_style(name)
        assert st["color"] == palette.color(name)
        assert st["linestyle"] == palette.linestyle(name) and st["marker"] == palette.marker(name)
        assert st["markevery"] is not None
        pale = style.contrast_on_white(palette.color(name)) < style.PALE_CONTRAST
        assert ("path_effects" in st) == pale
        if pale:
            assert st["markeredgecolor"] == style.DARK_EDGE
    assert {n for n in palette.CONTROLLERS if style.is_pale(n)} == {"smc-eps-sign", "smc-sat", "smc-tanh-rho"}
    starts = {style.line_style(n)["markevery"][0] for n in palette.CONTROLLERS}
    assert len(starts) == len(palette.CONTROLLERS)  # every controller's markers start elsewhere
    assert style.marker_style("bst")["linestyle"] == "none"


def test_study_figures_draw_every_controller_in_its_palette_style(tmp_path, captured):
    heads = {n: trace(n, lag=0.5 + i) for i, n in enumerate(study_plan.HEADLINE)}
    with style.using(style.FigureOptions(dpi=60), title="Fig. 10"):
        figures.tracking_comparison(tmp_path / "fig10.png", traces=heads)
    laws = {n: trace(n, lag=0.3 + 0.1 * i) for i, n in enumerate(study_plan.TABLE2_LAWS)}
    with style.using(style.FigureOptions(dpi=60)):
        figures.laws_x1(tmp_path / "fig06.png", traces=laws, band=0.002, band_fraction=0.02)
        figures.cart_travel(tmp_path / "cart.png", traces={**heads, **laws})
    fig10, fig06, cart = captured
    for fig, names in ((fig10, heads), (fig06, laws)):
        by = lines_by_label(fig)
        for name in names:
            line = by[plotting.run_label(name)]
            assert line.get_color() == palette.color(name)
            assert line.get_marker() == palette.marker(name) and line.get_markevery()
    assert fig10._suptitle.get_text() == "Fig. 10" and fig06._suptitle is None
    # Fig. 6: the laws overlap on x1: a zoom panel on the transient and |e1| on a log scale
    assert len(fig06.axes) == 3 and fig06.axes[2].get_yscale() == "log"
    assert fig06.axes[1].get_xlim()[1] < 0.5 * fig06.axes[0].get_xlim()[1]
    bars = cart.axes[1].patches
    assert [b.get_facecolor()[:3] for b in bars] == [tuple(c / 255 for c in palette.rgb(n)) for n in {**heads, **laws}]


def test_every_controller_gets_a_panel_of_its_own_with_the_number_its_scale_hides(tmp_path, captured):
    """controllers_control.png and controllers_sliding.png: one panel per controller (the grid's spare
    cells hidden), each in its colour, with its peak |u| (the metric it is given) or the time |s| stays
    inside s_tol, and where it fell, under its title."""
    runs = {n: trace(n, lag=0.3 + 0.2 * i) for i, n in enumerate(("bst", "smc-st", "linear", "smc-sign"))}
    runs["linear"].signals["u_applied"][3] = -127.0  # a kick at t = 0.03 s, the scale of its panel alone
    runs["smc-sign"] = trace("smc-sign", fell=7.5, horizon=7.5)
    runs["smc-sign"].signals["s"][-1] = 40.0  # it fell: |s| grew past the usual top of 10
    with style.using(style.FigureOptions(dpi=50)):
        peaks = {n: float(np.max(np.abs(r["u_applied"]))) for n, r in runs.items()}  # as the metric u_max
        panels.control_comparison(tmp_path / "u.png", traces=runs, peaks={**peaks, "smc-st": None})
        panels.control_comparison(tmp_path / "two.png", traces={n: runs[n] for n in ("bst", "linear")}, peaks=peaks)
        panels.surfaces_comparison(
            tmp_path / "s.png", traces=runs, s_tol=1e-4, sliding_times={"bst": 0.699, "smc-st": None}
        )
    u, two, s = captured
    assert len(two.axes) == 2 and two.get_size_inches()[0] < u.get_size_inches()[0]  # two panels, not a row of 3
    for fig in (u, s):
        shown = [a for a in fig.axes if a.get_visible()]
        assert len(shown) == len(runs) and len(fig.axes) == 6  # 2 rows of 3, 2 cells hidden
        for a, name in zip(shown, runs):
            title = a.get_title(loc="left")
            assert title.startswith(plotting.run_label(name) + "\n")
            assert a.get_lines()[0].get_color() == palette.color(name)
            assert ("; fell at 7.5 s" in title) == (name == "smc-sign")
    notes = [a.get_title(loc="left").split("\n")[1] for a in u.axes if a.get_visible()]
    assert notes[:3] == [f"peak |u| {peaks['bst']:.3g} N", "peak |u| not measured", "peak |u| 127 N"]
    assert notes[3] == f"peak |u| {peaks['smc-sign']:.3g} N; fell at 7.5 s"
    notes = [a.get_title(loc="left").split("\n")[1] for a in s.axes if a.get_visible()]
    assert notes[:3] == ["|s| < 1e-4 from 0.699 s on", "never stays below 1e-4", "never stays below 1e-4"]
    assert all(a.get_yscale() == "log" and a.get_ylim() == (1e-9, 1e3) for a in s.axes if a.get_visible())
    assert [ln.get_xdata()[0] for ln in s.axes[0].get_lines()[2:]] == [0.699]  # the dashed mark


def test_a_chattering_line_goes_under_the_others(tmp_path, captured):
    calm = trace("bst")
    loud = trace("smc-sign")
    loud.signals["e"] = 1e-4 * (1 + 0.9 * (-1.0) ** np.arange(len(loud)))  # sign(s) zig-zags every sample
    with style.using(style.FigureOptions(dpi=50)):
        figures.error_comparison(
            tmp_path / "fig12.png", traces={"bst": calm, "smc-sign": loud}, band=0.002, band_fraction=0.02
        )
    ax = captured[0].axes[1]
    by = {ln.get_color(): ln for ln in ax.get_lines()}
    assert by[palette.color("smc-sign")].get_zorder() < by[palette.color("bst")].get_zorder()
    assert by[palette.color("smc-sign")].get_alpha() < 1


def test_the_study_and_the_sweep_use_no_colour_of_their_own():
    """Every controller colour comes from palette.py: no table of colours elsewhere."""
    hexes = re.compile(r"#[0-9A-Fa-f]{6}")
    ok = set(palette.CONTROLLERS[n][0].upper() for n in palette.CONTROLLERS)
    for mod in (
        "stc_mujoco/outputs/figures.py",
        "stc_mujoco/outputs/plotting.py",
        "stc_mujoco/outputs/beyond_figures.py",
        "stc_mujoco/outputs/lag_figures.py",
        "stc_mujoco/sweeps/figures.py",
    ):
        text = (ROOT / mod).read_text()
        assert not any(h.upper() in ok for h in hexes.findall(text)), mod  # controller colours by name only
        assert "COLORS = {" not in text


# --- sweeps ---------------------------------------------------------------------------------------


def write(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def sweep_doc(**kw) -> dict:
    return {
        "name": "tiny",
        "base": str(PAPER),
        "set": {"horizon": 0.5, "metrics.steady_window": 0.25},
        "controllers": ["bst", "smc-st", "fl"],
        "axes": {"delay": [0, 2, 5, 40]},
        "tracks": {"steady_state_error": 0.05},
        **kw,
    }


def test_repeats_without_noise_warn_in_one_line(tmp_path):
    warned = sweep_plan.load(write(tmp_path / "a.yaml", sweep_doc(repeats=3)))
    (w,) = warned.warnings
    assert "\n" not in w and w.startswith("repeats: 3") and "identical copies" in w
    quiet = [
        sweep_doc(repeats=1),
        sweep_doc(repeats=3, axes={"noise_theta": [0, 0.01]}),
        sweep_doc(repeats=3, set={"perturbation.disturbance.kind": "white", "perturbation.disturbance.amplitude": 1}),
        sweep_doc(repeats=2, set={"horizon": 0.5, "perturbation.noise.theta_dot": 0.1}),
    ]
    for i, doc in enumerate(quiet):
        assert sweep_plan.load(write(tmp_path / f"q{i}.yaml", doc)).warnings == (), doc


def test_delay_values_and_labels_read_in_ms(tmp_path):
    p = sweep_plan.load(write(tmp_path / "d.yaml", sweep_doc(set={"horizon": 0.5, "control_dt": 0.002})))
    (delay,) = p.axes
    assert labels.value_text(5, delay, 0.002) == "5 (10 ms)"
    assert labels.value_text(5, delay, 0.002, sep="\n") == "5\n(10 ms)"
    assert labels.axis_label(delay, 0.002) == "delay (control periods of 2 ms)"
    assert summary._val(40, delay, 0.002) == "40 (80 ms)"  # no "(xK)" of a zero nominal
    force = sweep_plan.load(write(tmp_path / "f.yaml", sweep_doc(axes={"force_limit": [None, 5]}))).axes[0]
    assert labels.value_text(None, force) == "no limit" and summary._val(5.0, force) == "5"


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    """A 1-axis delay sweep with identical repeats, through the CLI in three formats."""
    d = tmp_path_factory.mktemp("tiny")
    path = write(d / "tiny.yaml", sweep_doc(repeats=2))
    out = d / "out"
    r = main_cli("sweep", path, "--out", out, "--quiet", "--format", "svg,png", "--format", "pdf", "--dpi", "60")
    assert r.returncode == 0, r.stderr
    return path, out, r


def test_sweep_writes_each_format_and_the_summary_says_what_it_means(tiny_sweep):
    path, out, r = tiny_sweep
    assert r.stderr.count("warning: repeats: 2") == 1
    files = sorted(p.name for p in (out / "figures").iterdir())
    assert files == ["line_delay.pdf", "line_delay.png", "line_delay.svg"]
    assert pdf_fonts((out / "figures" / "line_delay.pdf").read_bytes())[1] >= 1
    assert png_size((out / "figures" / "line_delay.png").read_bytes())[0] == round(8.5 * 60)
    md = (out / "summary.md").read_text()
    assert "**Warning**: repeats: 2" in md
    assert summary.MARGINS_KEY in md and "(xK)" in summary.MARGINS_KEY
    assert "| delay (control periods of 1 ms) | `perturbation.delay` | 0 (0 ms) | 0 (0 ms), 2 (2 ms)," in md
    assert "`wall` (s) is the run's share of its batch's wall time" in md
    assert "- [`figures/line_delay.svg`](figures/line_delay.svg) (also [png](figures/line_delay.png), " in md


def test_sweep_line_plot_draws_markers_only_in_palette_colours(tiny_sweep, tmp_path, captured):
    path, out, _ = tiny_sweep
    p = sweep_plan.load(path)
    write_figures(tmp_path, p, read_rows(out / "results.sqlite"), style.FigureOptions(dpi=40))
    (fig,) = captured
    by = lines_by_label(fig)
    for name in p.controllers:
        line = by[name]
        assert line.get_linestyle() == "None" and line.get_marker() == palette.marker(name)
        assert line.get_color() == palette.color(name)
    # discrete, unevenly spaced delays are placed evenly and labelled with their milliseconds
    labels = [t.get_text() for t in fig.axes[1].get_xticklabels()]
    assert labels == ["0\n(0 ms)", "2\n(2 ms)", "5\n(5 ms)", "40\n(40 ms)"]
    # equal values of two controllers do not sit on top of each other
    xs = {n: by[n].get_transform().transform(np.column_stack(by[n].get_data()))[0, 0] for n in p.controllers}
    assert len({round(x, 3) for x in xs.values()}) == len(p.controllers)


def test_sweep_heatmaps_mark_the_nominal_cell_and_explain_the_fall_map(tmp_path, captured):
    doc = sweep_doc(axes={"delay": [0, 5], "pole_mass": ["x1", "x4"]}, controllers=["bst"])
    path = write(tmp_path / "h.yaml", doc)
    r = main_cli("sweep", path, "--out", tmp_path / "out", "--quiet", "--no-titles")
    assert r.returncode == 0, r.stderr
    captured.clear()  # the sweep's own figures, drawn in this process: only those drawn again below are read
    p = sweep_plan.load(path)
    files = write_figures(tmp_path / "again", p, read_rows(tmp_path / "out" / "results.sqlite"))
    assert [f.name for f in files] == ["mse_delay_pole_mass.png", "falls_delay_pole_mass.png"]
    mse, falls = captured
    for fig in (mse, falls):
        ax = fig.axes[0]
        boxes = [b for b in ax.patches if b.get_linestyle() == "--"]
        assert [(b.get_x(), b.get_y(), b.get_width(), b.get_height()) for b in boxes] == [(-0.5, -0.5, 1, 1)]
        assert [t.get_text() for t in ax.get_xticklabels()] == ["0\n(0 ms)", "5\n(5 ms)"]
        bar = fig.axes[-1]
        assert "\n" in bar.get_ylabel() or len(bar.get_ylabel()) < 35  # fits beside one row of panels
    texts = [t.get_text() for t in falls.legends[0].get_texts()]
    assert texts[:3] == [
        "fell (every run; paler: some of them)",
        "did not fall, but some run does not track",
        "every run tracks",
    ]
    assert any("nominal" in t for t in texts)
    assert "some run fell" in mse.legends[0].get_texts()[0].get_text()


# --- the study through the command line ------------------------------------------------------------


def test_bad_figure_flags_exit_2_in_one_line(tmp_path):
    for flags, message in (
        (["--format", "gif"], "error: --format: expected png, pdf, svg or several joined by commas"),
        (["--dpi", "5"], "error: --dpi: must be from 30 to 1,200 (got 5)"),
    ):
        r = main_cli("study", PAPER, "--out", tmp_path / "x", *flags)
        assert r.returncode == 2 and r.stderr.startswith(message) and r.stderr.count("\n") == 1, r.stderr
        assert not (tmp_path / "x").exists()


def test_time_markers_are_spread_over_the_run_and_staggered():
    t = np.linspace(0, 20, 20001)
    a, b = style.time_markevery("bst", t), style.time_markevery("smc-st", t)
    assert len(a) == len(b) == style.MARKERS_PER_LINE
    assert all(abs(t[i] - t[j]) > 0.1 for i, j in zip(a, b))
    assert math.isclose(t[a[1]] - t[a[0]], 2.0, abs_tol=1e-3)


def test_a_sweep_where_every_run_falls_still_draws_its_figures(tmp_path):
    """No MSE to place on the log axis (found by tests/test_adversarial.py): the panel says why."""
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        f"base: {PAPER}\nset: {{horizon: 0.2, plant.force_limit: 0.1}}\ncontrollers: [bst]\n"
        "axes:\n  initial.theta: [1.5, 1.55]\n"
    )
    r = main_cli("sweep", sweep, "--out", tmp_path / "out", "--quiet", "--workers", "1")
    assert r.returncode == 0, r.stderr
    assert [p.name for p in (tmp_path / "out" / "figures").glob("line_*.png")]
    assert "| bst | 2 | 0 | 0.0 % | 2 |" in (tmp_path / "out" / "summary.md").read_text()
