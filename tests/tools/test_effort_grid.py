"""tools/effort_grid.py (`make effort`): the full grids of report section 6.5 through the analysis' own code,
here on a tiny grid in this process: every file it names, with the runs and the section's numbers."""

from __future__ import annotations

import csv

from helpers import PAPER

from stc_mujoco.study.analyses import effort
from tools import effort_grid

TINY = effort.Grid(
    alphas=(2.0, 4.0),
    omegas=(8.0,),
    c2s=(5.0,),
    starts=((0.1, -0.5),),
    horizon=0.5,
    masses=(1.0,),
    lengths=(4.0,),
    mismatch_c2s=(0.0, 10.0),
    mismatch_horizon=0.5,
    lqr_rs=(10.0,),  # and the study's own r = 1
    linear_poles=(20.0,),  # and the study's own k/phi = 180
)


def test_the_full_grid_tool_writes_the_runs_the_section_and_the_figure(tmp_path, monkeypatch):
    monkeypatch.setattr(effort, "FULL", TINY)
    assert effort_grid.main([str(PAPER), "--out", str(tmp_path), "--workers", "1"]) == 0
    rows = list(csv.DictReader(open(tmp_path / "beyond_effort.csv")))
    # alpha x (smc-st, bst at c2 = 5) x (the paper's x(0), one more start), and each baseline at two knobs
    assert len(rows) == 2 * 2 * 2 + 2 * 2 * 2
    assert {r["controller"] for r in rows} == {"smc-st", "bst", "lqr", "linear"}
    assert {float(r["lqr_r"]) for r in rows if r["controller"] == "lqr"} == {1.0, 10.0}
    mismatch = list(csv.DictReader(open(tmp_path / "beyond_effort_mismatch.csv")))
    assert [float(r["c2"]) for r in mismatch] == [0.0, 10.0] and float(mismatch[0]["length"]) == 2.0
    text = (tmp_path / "effort.md").read_text()
    assert text.startswith("# Equal effort on the full grids") and "(0.2, 0.1); (0.1, -0.5)" in text
    assert (tmp_path / "beyond_equal_effort.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
