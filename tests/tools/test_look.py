"""The look of the outputs: the palette, and recordings opened in the real Rerun viewer.

The viewer tests run `rerun --headless` (software Vulkan: Debian packages libvulkan1 and
mesa-vulkan-drivers; .ci/run installs them). Where the viewer cannot start they fail with
the reason. STC_MUJOCO_SKIP_VIEWER=1 turns that into a skip (with the reason) for machines
where it cannot run; CI does not set it. One viewer session serves every viewer test.
"""

from __future__ import annotations

import itertools
import math
import os

import numpy as np
import pytest

from stc_mujoco.analysis.trace import Trace
from stc_mujoco.control.controllers import REGISTRY
from stc_mujoco.outputs import palette
from tools.viewer import ViewerUnavailable, pixels, png_size, viewer_problem

# --- palette -------------------------------------------------------------------------------

# Machado, Oliveira & Fernandes (2009), severity 1.0, applied to linear RGB.
CVD = {
    "protanopia": ((0.152286, 1.052583, -0.204868), (0.114503, 0.786281, 0.099216), (-0.003882, -0.048116, 1.051998)),
    "deuteranopia": ((0.367322, 0.860646, -0.227968), (0.280085, 0.672501, 0.047413), (-0.011820, 0.042940, 0.968881)),
    "tritanopia": ((1.255528, -0.076749, -0.178779), (-0.078411, 0.930809, 0.147602), (0.004733, 0.691367, 0.303900)),
    "normal": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
}
VIEWER_BACKGROUND = (18, 20, 22)  # the 3D view's and the plots' background, dark theme


def seen_as(rgb, vision: str):
    """CIELAB of `rgb` (0..255) as seen with `vision`."""
    lin = [palette.to_linear(v / 255) for v in rgb]
    out = [min(1.0, max(0.0, sum(m * v for m, v in zip(row, lin)))) for row in CVD[vision]]
    return palette._lab(out, linear=True)


def contrast(a, b) -> float:
    """WCAG contrast ratio of two sRGB colours (0..255)."""

    def lum(c):
        r, g, b = (palette.to_linear(v / 255) for v in c)
        return 0.2126 * r + 0.7152 * g + 0.0722 * b

    hi, lo = sorted((lum(a), lum(b)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


def test_palette_covers_the_registry_with_one_colour_marker_and_style_each():
    assert set(palette.CONTROLLERS) == set(REGISTRY)
    names = list(REGISTRY)
    assert len({palette.color(n) for n in names}) == len(names)
    assert len({palette.marker(n) for n in names}) == len(names)  # the greyscale channel
    assert len({(str(palette.linestyle(n)), palette.marker(n)) for n in names}) == len(names)
    for n in names:
        assert palette.rgb(n) == palette.hex_to_rgb(palette.color(n))
        assert palette.color(n).startswith("#") and len(palette.color(n)) == 7


@pytest.mark.parametrize("vision", list(CVD))
def test_controller_colours_stay_apart_for_colour_blind_readers(vision):
    """Smallest CIELAB distance between two controllers, simulated vision: >= 11."""
    worst = min(
        (math.dist(seen_as(palette.rgb(a), vision), seen_as(palette.rgb(b), vision)), a, b)
        for a, b in itertools.combinations(REGISTRY, 2)
    )
    assert worst[0] >= 11.0, worst


def test_controller_and_series_colours_stand_out_on_the_viewer_background():
    for n in REGISTRY:
        assert contrast(palette.rgb(n), VIEWER_BACKGROUND) >= 3.0, n
    for s, c in palette.SERIES_COLORS.items():
        assert contrast(palette.hex_to_rgb(c), VIEWER_BACKGROUND) >= 3.0, s


def test_series_drawn_together_have_different_colours():
    for a, b in (("theta", "theta_ref"), ("theta_dot", "theta_dot_ref"), ("u", "u_applied"), ("cart_x", "cart_v")):
        d = math.dist(palette._lab(palette.series_rgb(a)), palette._lab(palette.series_rgb(b)))
        assert d > 25, (a, b, d)


def test_unknown_names_get_a_deterministic_fallback():
    assert palette.color("my-controller") == palette.color("my-controller")
    assert palette.marker("my-controller") == palette.marker("my-controller")
    assert palette.linestyle("my-controller") == palette.linestyle("my-controller")
    assert palette.color("my-controller") != palette.color("your-controller")
    assert palette.color("my-controller") not in {palette.color(n) for n in REGISTRY}
    assert contrast(palette.rgb("my-controller"), VIEWER_BACKGROUND) >= 3.0


def test_colors_of_a_comparison_are_distinct_and_keep_registry_colours():
    names = ["bst", "mine", "mine2", "x", "y", "z", "fl", "smc-st"]
    got = palette.colors(names)
    assert list(got) == names
    assert got["bst"] == palette.color("bst") and got["fl"] == palette.color("fl")
    labs = [palette._lab(palette.hex_to_rgb(c)) for c in got.values()]
    assert min(math.dist(a, b) for a, b in itertools.combinations(labs, 2)) >= palette.MIN_DISTANCE
    assert palette.colors(names) == got  # deterministic


def test_hex_rgb_round_trip_and_errors():
    assert palette.hex_to_rgb("#DC050C") == (220, 5, 12)
    assert palette.rgb_to_hex((220, 5, 12)) == "#DC050C"
    with pytest.raises(ValueError, match="expected a colour"):
        palette.hex_to_rgb("red")


# --- the real viewer -----------------------------------------------------------------------

SIZE = (1600, 1000)
MIN_PANEL_PX = 150


def chromatic(png: bytes, min_chroma: int = 24) -> np.ndarray:
    """Boolean mask (h, w) of the pixels with colour: max - min of R, G, B >= `min_chroma`.

    The empty 3D view is dark grey with grey grid lines, rail and marks: no such pixels.
    """
    px = pixels(png).astype(int)
    return (px.max(axis=2) - px.min(axis=2)) >= min_chroma


def _hue(rgb) -> float:
    r, g, b = (v / 255 for v in rgb)
    mx, mn = max(r, g, b), min(r, g, b)
    if mx == mn:
        return 0.0
    if mx == r:
        h = (g - b) / (mx - mn) % 6
    elif mx == g:
        h = (b - r) / (mx - mn) + 2
    else:
        h = (r - g) / (mx - mn) + 4
    return 60.0 * h


def _hue_distance(a: float, b: float) -> float:
    d = abs(a - b) % 360
    return min(d, 360 - d)


@pytest.fixture(scope="module")
def looked(tmp_path_factory):
    """Three runs (bst, smc-st, fl, 2 s) through the real command line, one more recording of
    bst with a finite rail and an actuator lag, and shots of them from one viewer session."""
    from helpers import PAPER, main_cli

    from stc_mujoco.outputs.recording import write_recording
    from tools.viewer import Viewer

    problem = viewer_problem()
    if problem:
        if os.environ.get("STC_MUJOCO_SKIP_VIEWER") == "1":
            pytest.skip(f"STC_MUJOCO_SKIP_VIEWER=1: {problem}")
        pytest.fail(f"the viewer tests cannot run: {problem}", pytrace=False)
    out = tmp_path_factory.mktemp("look")
    names = ["bst", "smc-st", "fl"]
    r = main_cli("run", PAPER, *[a for n in names for a in ("--controller", n)], "--out", out, "--set", "horizon=2")
    assert r.returncode == 0, r.stderr
    lag = out / "lag.rrd"
    write_recording(lag, Trace.from_csv(out / "bst" / "trace.csv"), rail=2.0, actuator_tau=0.02)
    shots = {}
    try:
        with Viewer(size=SIZE, log=out / "viewer.log") as v:
            v.open(out / "bst" / "bst.rrd")
            shots["opened"] = v.shot(None, views={"3D"})
            shots["opened_cursor"] = v.cursor()
            shots["middle"] = v.shot("middle", views={"3D"})  # its plots' sizes: see test_no_panel...
            shots["end"] = v.shot("end", views={"3D"})
            v.open(lag)
            shots["lag"] = v.shot("end", views={"3D"})
            v.open(out / "compare.rrd")
            shots["compare"] = v.shot("middle")
            assert v.set_active_tab("bst")
            shots["compare_bst"] = v.shot("middle")
    except ViewerUnavailable as err:
        pytest.fail(f"the headless viewer did not start: {err}", pytrace=False)
    shots["names"] = names
    shots["out"] = out
    return shots


def _three_d(shot):
    return [s for s in shot.views if s.view_class == "3D" and s.size]


def test_every_view_reports_ok(looked):
    for key in ("opened", "middle", "end", "lag", "compare", "compare_bst"):
        bad = [str(s) for s in looked[key].views if not s.ok]
        assert not bad, f"{key}: {bad}"


def test_the_viewer_opens_a_run_at_its_start(looked):
    timeline, cursor, start, _ = looked["opened_cursor"]
    assert timeline == "sim_time"
    assert cursor == start == 0


def _check_3d_not_empty(shot, what):
    (view,) = _three_d(shot)
    mask = chromatic(shot.view_png[view.view_id])
    assert mask.mean() >= 0.004, f"{what}: 3D view {view.name!r} has {mask.mean():.4%} coloured pixels (empty?)"
    # the cart-pole is in the middle third of the view, where the tracking eye keeps it
    h, w = mask.shape
    cols = np.flatnonzero(mask.any(axis=0))
    assert w / 4 < cols.mean() < 3 * w / 4, f"{what}: the cart-pole is off centre (columns {cols.min()}..{cols.max()})"


def test_3d_view_not_empty_at_start(looked):
    _check_3d_not_empty(looked["opened"], "start")


def test_3d_view_not_empty_in_the_middle(looked):
    _check_3d_not_empty(looked["middle"], "middle")


def test_3d_view_not_empty_at_the_end(looked):
    _check_3d_not_empty(looked["end"], "end")


def test_3d_view_not_empty_with_a_finite_rail_and_a_lag(looked):
    _check_3d_not_empty(looked["lag"], "rail/lag end")
    titles = [s.name for s in looked["lag"].views]
    assert any("lag τ = 0.02 s" in t for t in titles), titles


def test_no_panel_is_shorter_than_150_px(looked):
    """Measured on the comparison's overview and on a run's tab. A single run's recording has the same
    plots in the same column (outputs.recording: run_plots beside the 3D view at the same shares), with
    no tab bar above them, so they are at least as tall as the tab's: checked here by their titles,
    each of its view screenshots costing a frame of the software renderer (about 1 CPU-s)."""
    for key in ("compare", "compare_bst"):
        shown = [s for s in looked[key].views if s.size and s.view_class in ("3D", "TimeSeries")]
        assert len(shown) >= 9, [str(s) for s in looked[key].views]  # 3 tiles + 6 overlays; 1 + 8 plots
        short = [str(s) for s in shown if s.size[1] < MIN_PANEL_PX]
        assert not short, f"{key}: panels under {MIN_PANEL_PX} px at {SIZE}: {short}"
    single = sorted(s.name for s in looked["middle"].views if s.view_class == "TimeSeries")
    tab = [s.name for s in looked["compare_bst"].views if s.view_class == "TimeSeries" and s.size]
    assert len(tab) == 8 and sorted(n.removeprefix("bst: ") for n in tab) == single
    assert png_size(looked["middle"].png) == SIZE


def test_compare_shows_each_run_in_its_own_colour(looked):
    names = looked["names"]
    expected = {n: palette.hex_to_rgb(c) for n, c in palette.colors(names).items()}
    tiles = {s.name: s for s in _three_d(looked["compare"]) if s.name in names}
    assert sorted(tiles) == sorted(names), [str(s) for s in looked["compare"].views]
    seen = {}
    for n, view in tiles.items():
        png = looked["compare"].view_png[view.view_id]
        px, mask = pixels(png), chromatic(png)
        assert mask.mean() >= 0.003, f"tile {n}: empty ({mask.mean():.4%} coloured pixels)"
        hues = np.array([_hue(p) for p in px[mask][:: max(1, mask.sum() // 4000)]])
        # the dominant hue (histogram peak, 10 degree bins) is the run's own
        hist = np.bincount((hues // 10).astype(int) % 36, minlength=36)
        seen[n] = 10 * hist.argmax() + 5
        assert _hue_distance(seen[n], _hue(expected[n])) <= 15, (n, seen[n], _hue(expected[n]))
    distinct = {round(h / 20) for h in seen.values()}
    assert len(distinct) == len(names), seen


def test_a_shot_saves_the_picture_and_one_png_per_view_on_screen(looked, tmp_path):
    shot = looked["compare_bst"]
    shot.save(tmp_path / "shot.png", tmp_path / "views")
    assert (tmp_path / "shot.png").read_bytes() == shot.png
    on_screen = [s for s in shot.views if s.size]
    files = {p.name: png_size(p.read_bytes()) for p in (tmp_path / "views").glob("*.png")}
    assert len(files) == len(on_screen) == len(shot.view_png) >= 9
    assert files["cart-pole_bst.png"] == shot.view("cart-pole: bst").size


def test_screenshot_writes_the_picture_and_one_per_view(looked, tmp_path):
    """The one-call API (a viewer of its own, so the slow tier): `screenshot(rrd, png, time=...)`."""
    from tools.viewer import screenshot

    png = tmp_path / "shot.png"
    views = screenshot(looked["out"] / "fl" / "fl.rrd", png, time="end", per_view_dir=tmp_path / "views")
    assert png_size(png.read_bytes()) == SIZE
    assert views and all(s.ok for s in views), [str(s) for s in views]
    assert (tmp_path / "views" / "cart-pole_fl.png").is_file()
    assert {s.name for s in views} >= {"cart-pole: fl", "tracking θ vs θ_ref [rad]"}
