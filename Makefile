# Two commands do everything on a fresh machine: `make study` and `make test`.
# Both create the virtual environment .venv on first use and reuse it after.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
EXTRAS ?= dev,dask,pandas

.PHONY: venv test test-slow test-all lint docs study bench sweep tune tune-seeds validate effort clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@# A venv without pip (0.1 s against 4.7 s with ensurepip); the system pip puts uv in it, and uv
	@# installs the package and pip (for `.venv/bin/pip` later), about 3 times faster than pip (a cold
	@# install 22 s against pip's 62 s here). Where either cannot be done, pip does it all.
	($(PYTHON) -m venv --without-pip $(VENV) && $(PYTHON) -m pip --python $(PY) install --quiet uv \
	  && $(PY) -m uv pip install --quiet --python $(PY) pip -e '.[$(EXTRAS)]') \
	  || ($(PYTHON) -m venv $(VENV) && $(PY) -m pip install --quiet -e '.[$(EXTRAS)]')
	@# The bytecode, written once here, so the many processes of a study or a test run do not each
	@# compile what they import (where PYTHONDONTWRITEBYTECODE is set they would, every time): the
	@# package (an editable install, which no installer compiles) and the dependencies, but not their
	@# own test suites or what nothing here imports (12 s on two cores, uv's --compile-bytecode of
	@# every file 16-21 s). numba's cache is filled at the same time (stc_mujoco.sim.warmup, one core).
	$(PY) -m stc_mujoco.sim.warmup & warm=$$!; \
	  $(PY) -m compileall -q -j 0 -x '/tests?/|/site-packages/(OpenGL|pygments)/' stc_mujoco tools \
	  "$$($(PY) -c 'import sysconfig; print(sysconfig.get_path("purelib"))')" >/dev/null; compiled=$$?; \
	  wait $$warm && [ $$compiled = 0 ]
	touch $(STAMP)

# Tests on two worker processes (pytest-xdist); the tests of one file stay on one worker
# (tests/conftest.py), handed out in the order of the collection, the longest groups first
# (conftest.LONGEST_FIRST). TEST_WORKERS=0 runs them in this process. `make test` is the fast tier
# (2-3 minutes from a clean clone); `make test-slow` the tests that repeat its real parts at
# length (tests/conftest.py: SLOW) and hypothesis' full example counts; `make test-all` both.
TEST_WORKERS ?= 2
PYTEST = $(PY) -m pytest -q $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder)
test: lint
	$(PYTEST) -m "not slow" --hypothesis-profile=fast

test-slow: $(STAMP)
	$(PYTEST) -m slow

test-all: lint
	$(PYTEST)

lint: $(STAMP)
	$(VENV)/bin/ruff check stc_mujoco tests benchmarks examples tools
	$(VENV)/bin/ruff format --check stc_mujoco tests benchmarks examples tools

docs: $(STAMP)
	$(PY) -c "from stc_mujoco.outputs.schema_doc import write_reference; from stc_mujoco.sweeps.axes import ALIASES; from stc_mujoco.sweeps.plan import SweepFile; write_reference('docs/schema.md', SweepFile, ALIASES)"

study: $(STAMP)
	$(PY) -m stc_mujoco study studies/paper.yaml

validate: $(STAMP)
	$(PY) -m stc_mujoco validate

bench: $(STAMP)
	$(PY) -m stc_mujoco bench

sweep: $(STAMP)
	$(PY) -m stc_mujoco sweep studies/sweep_mass_length.yaml

tune: $(STAMP)
	$(PY) -m stc_mujoco tune studies/tune_equal_effort.yaml

# The README's tuning table: the three variants (force constrained, force saturated, the steady
# window's MSE), each tuned once per seed 0-4 into out/tune/<name>/seed-N with seeds.md over them.
# About 16 min per variant on a quiet two-core machine by the tool's estimate, hours on a loaded one
# (README: what was measured); `--resume` continues where a stop left each seed, and
# TUNE_ARGS="--trials 20" runs the smaller budget the README's table reports.
TUNE_SEEDS ?= 0-4
tune-seeds: $(STAMP)
	for f in equal_effort steady_mse saturated; do \
	  $(PY) -m stc_mujoco tune studies/tune_$$f.yaml --seeds $(TUNE_SEEDS) --yes $(TUNE_ARGS) || exit $$?; done

# The full grids of report section 6.5 (equal effort, and bst over c2 on the mismatched plants) under
# out/effort; `make study` runs a smaller grid. A sweep's axes move the plant, not the gains.
effort: $(STAMP)
	$(PY) -m tools.effort_grid studies/paper.yaml --out out/effort

clean:
	rm -rf out .pytest_cache

# Screenshots of the study's recordings in the real Rerun viewer (headless, software Vulkan:
# Debian packages libvulkan1 and mesa-vulkan-drivers) under out/look/: every run at its start,
# middle and end, and compare.rrd. On the default out/study (run first if missing) it also
# refreshes docs/look_bst.png for the README.
.PHONY: look
LOOK_STUDY ?= out/study
LOOK_OUT   ?= out/look
look: $(STAMP)
	@if [ ! -f $(LOOK_STUDY)/compare.rrd ]; then \
	  if [ "$(LOOK_STUDY)" = out/study ]; then $(MAKE) study; \
	  else echo "make look: no $(LOOK_STUDY)/compare.rrd (run the study there first)" >&2; exit 1; fi; \
	fi
	$(PY) -m tools.look $(LOOK_STUDY) $(LOOK_OUT) $(if $(filter out/study,$(LOOK_STUDY)),--docs bst)
