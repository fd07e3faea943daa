"""Fixtures shared by the test folders (which mirror the package); plain helpers are in helpers.py."""

import contextlib
import hashlib
import io
from pathlib import Path
from typing import NamedTuple

import pytest
from helpers import PAPER, ROOT, SHORT_STUDY
from hypothesis import settings

# `make test` runs `--hypothesis-profile=fast` (a fifth of each test's examples: helpers.examples);
# `make test-slow` and `make test-all` run hypothesis' default of 100 a test, scaled the same way.
settings.register_profile("fast", max_examples=20)

# The slow tier (`make test-slow`; `make test` leaves it out and stays within 3 minutes from a
# clean clone): tests that repeat what a fast test already drives through the same real part (one
# real Dask cluster, one install, one kill-and-resume of each command stay fast), at minutes each on
# two cores. A name here must match a test (checked at collection), whole files end in "/".
SLOW = (
    "tests/e2e/test_study.py::test_study_is_deterministic_and_figure_flags_change_only_the_figures",
    "tests/report/test_report.py::test_a_wider_band_is_named_in_the_figures_and_the_report",
    "tests/sweeps/test_sweep.py::test_stopped_then_resumed_gives_the_rows_of_a_whole_run[Ctrl-C]",
    "tests/sweeps/test_sweep.py::test_shipped_sweep_loads_expands_and_runs_small",
    "tests/sweeps/test_dask.py::test_the_engine_travels_with_every_task_to_the_dask_workers",
    "tests/sweeps/test_dask.py::test_a_law_that_kills_its_dask_worker_stops_the_sweep_in_one_line",
    "tests/sweeps/test_dask.py::test_the_last_dask_worker_gone_stops_the_sweep_in_one_line_and_resume_continues",
    "tests/sweeps/test_dask.py::test_a_scheduler_killed_mid_sweep_ends_in_one_line_and_keeps_the_rows",
    "tests/sweeps/test_dask.py::test_a_result_lost_with_its_worker_before_it_is_fetched_is_one_line_not_a_wait",
    "tests/sweeps/test_sweep.py::test_dask_local_cluster_gives_the_rows_of_a_local_run",
    "tests/tune/test_tune.py::test_a_dead_worker_or_sigterm_stops_the_tune_in_one_line_and_resume_gives_a_whole_run",
    "tests/tune/test_tune.py::test_trials_are_numbered_by_slot_the_same_after_a_kill_inside_ask",
    "tests/tune/test_tune.py::test_dask_local_cluster_gives_the_trials_of_a_local_run",
    "tests/control/test_own_controllers.py::test_own_controllers_run_in_a_sweep_on_two_worker_processes",
    "tests/e2e/test_install.py::test_a_study_of_your_own_model_in_your_own_folder",
    "tests/e2e/test_install.py::test_run_and_sweep_of_shipped_files_by_name",
    "tests/outputs/test_output_safety.py::test_a_sweep_worker_killed_stops_the_sweep_in_one_line_and_resume_continues",
    "tests/e2e/test_cli.py::test_a_sweep_of_days_is_refused_without_yes_in_one_line",
    "tests/e2e/test_own_model.py::test_a_sweep_moves_the_model_s_parameters",
    "tests/tune/test_variants.py::test_ctrl_c_over_seeds_counts_every_seed_and_resume_ends_as_a_whole_run",
    "tests/tune/test_variants.py::test_make_tune_runs_through_the_command_line_with_the_linear_baselines",
    "tests/tune/test_tune.py::test_a_resumed_tune_of_a_changed_law_is_refused",  # the sweep's twin stays fast
    "tests/tune/test_tune.py::test_own_controllers_are_tuned_as_the_readme_says",
    "tests/outputs/test_output_safety.py::test_a_killed_study_leaves_no_process_behind[15]",  # [9] stays fast
    "tests/outputs/test_output_safety.py::test_a_law_that_ends_its_worker_stops_the_sweep_in_one_line[sys.exit]",
    "tests/outputs/test_output_safety.py::test_a_law_that_ends_its_worker_stops_the_sweep_in_one_line[KeyboardInterrupt]",
    "tests/tools/test_look.py::test_screenshot_writes_the_picture_and_one_per_view",  # a second viewer session
)


@pytest.fixture
def run_cli(monkeypatch):
    """The command line in this process (`helpers.main_cli`), from the repository's root."""
    from helpers import main_cli

    monkeypatch.chdir(ROOT)
    return main_cli


class ShortStudy(NamedTuple):
    """The shared short study: its output directory, what it printed on stderr, its results."""

    out: Path
    stderr: str
    results: object  # study.run.StudyResults


@pytest.fixture(scope="session")
def short_study(tmp_path_factory) -> ShortStudy:
    """The paper's study at a 1 s horizon, run once in this process (`study.run.run_study`, what
    `stc-mujoco study` calls; the command line itself is driven by tests/e2e/test_study.py's falls
    study) for every test that reads its outputs, its progress or its results."""
    from stc_mujoco.resolve import load_study
    from stc_mujoco.study.run import run_study

    def docs():
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((ROOT / "docs").glob("*"))}

    before = docs()
    out = tmp_path_factory.mktemp("study")
    sets = list(SHORT_STUDY[1::2])
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        res = run_study(load_study(PAPER, sets), out=out, source=str(PAPER), overrides=sets)
    assert docs() == before, "a study written elsewhere than out/study must not touch docs/"
    return ShortStudy(out, err.getvalue(), res)


GROUP = pytest.StashKey[str]()


def _slow(nodeid: str, name: str) -> bool:
    return nodeid == name or nodeid.startswith(name if name.endswith("/") else name + "[")


# The groups that take longest (seconds of one worker on a timeline of `make test`, 2026-12-20),
# longest first. xdist hands out groups in collection order (the Makefile turns off its reordering
# by number of tests), so these start first: a long group handed out last kept one worker busy for
# 11 s after the other had finished.
LONGEST_FIRST = (
    "short_study",  # 66 s: the short study and the tests that read it
    "tests/tools/test_look.py",  # 33 s: the real viewer
    "tests/control/test_own_controllers.py",  # 27 s
    "tests/outputs/test_output_safety.py",  # 25 s
    "tests/e2e/test_study.py",  # 14-22 s: the falls study through the command line
    "tests/core/test_yamlio.py",  # 18 s
    "tests/tune/test_tune.py",  # 14 s
    "tests/e2e/test_install.py",  # 11 s
    "tests/sweeps/test_sweep.py",  # 10 s
)


def pytest_collection_modifyitems(items):
    """Marks the slow tier (`SLOW`). Under pytest-xdist (`make test` runs `-n 2 --dist loadgroup`), the
    tests of one file run on one worker, so a module fixture is built once; every test reading the
    shared short study runs on the same worker, so that study is run once. The groups of
    `LONGEST_FIRST` come first, in its order."""
    modules = {item.nodeid.split("::")[0]: item.module for item in items if hasattr(item, "module")}
    for name in SLOW:
        path, _, function = name.partition("::")
        if path in modules and function and not hasattr(modules[path], function.split("[")[0]):
            raise pytest.UsageError(f"tests/conftest.py: SLOW names {name}, which is no test (renamed?)")
    for group in LONGEST_FIRST:
        if group != "short_study" and not (ROOT / group).is_file():
            raise pytest.UsageError(f"tests/conftest.py: LONGEST_FIRST names {group}, which is no test file (renamed?)")
    for item in items:
        if any(_slow(item.nodeid, name) for name in SLOW):
            item.add_marker(pytest.mark.slow)
        group = "short_study" if "short_study" in item.fixturenames else item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(group))
        item.stash[GROUP] = group
    rank = {g: i for i, g in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.stash[GROUP], len(rank)))  # stable: the rest as collected
