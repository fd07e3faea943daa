"""The commands of `stc-mujoco`: each parses nothing, takes the parsed arguments and calls the package.

Each returns the exit code; bad input raises `ConfigError` or `ParameterError` (one line, exit 2,
printed by `cli.main`). A note the user should see (a law of theirs that runs on numpy, why) goes
to stderr as `note: ...` before anything is simulated.

Each command imports the package's modules it needs inside its function, so that `stc-mujoco --help`
imports none of them and `cli.main` imports them with Ctrl-C held back: with every command's modules at
module level (numpy, pydantic, MuJoCo, matplotlib, scipy), `--help` took 20-66 times as long and `list`
1.4-4.9 times (medians of 10 interleaved runs, 0.33 s against 6.7-21.7 s on a loaded 2-core machine).
"""

from __future__ import annotations

import sys
from pathlib import Path

from stc_mujoco.cli.signals import stopped


def check(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.control import plugins
    from stc_mujoco.resolve import load_study

    study = load_study(args.study, args.set, load=False)  # finds the user's modules, runs none of their code
    if args.show:
        # the command's modules, imported when it runs: `--help` starts without them (module docstring)
        from stc_mujoco.outputs.schema_doc import annotated

        print(annotated(study))
        return 0
    p, c = study.plant, study.controller_model
    print(f"{args.study}: valid study {study.name!r}")
    if p.mjcf is not None:
        print(f"  model            {p.mjcf} (`stc-mujoco validate {args.study}` measures it against Eq. 2.2)")
    print(
        f"  plant            M={p.cart_mass:g} kg, m={p.pole_mass:g} kg, L={p.pole_half_length:g} m, "
        f"g={p.gravity:g} m/s^2"
        + (f", force limit {p.force_limit:g} N" if p.force_limit is not None else "")
        + (f", rail +-{p.rail:g} m" if p.rail is not None else "")
    )
    print(
        f"  controller model M={c.cart_mass:g} kg, m={c.pole_mass:g} kg, L={c.pole_half_length:g} m, "
        f"g={c.gravity:g} m/s^2"
        + (" (derived from the plant's model)" if c.source == "mjcf" else "")
        + ("" if _same_body(p, c) else "  (differs from the plant: a mismatch test)")
    )
    print(
        f"  horizon          {study.horizon:g} s: {study.ticks} control periods of {study.control_dt * 1e3:g} ms, "
        f"{study.ticks * study.substeps} physics steps of {study.physics_dt * 1e3:g} ms ({study.integrator})"
    )
    print(f"  controllers      {', '.join(study.controllers)}")
    for name in study.controllers:
        if ":" in name and name not in plugins.registered():
            loc = plugins.locate(name, study.roots)
            print(
                f"  runs code        {loc.module} ({loc.file}): run, study, sweep and tune import it, which runs its "
                "code like a Python script's; its gains are checked then"
            )
    return 0


def _same_body(plant, model) -> bool:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.config import ControllerModel
    from stc_mujoco.physics.analytic import SYMBOLS

    exact = ControllerModel.of_plant(plant)  # the plant's rigid body as a controller's model (armature folded in)
    return all(getattr(exact, f) == getattr(model, f) for f in (*SYMBOLS.values(), "pole_inertia_ratio"))


def validate(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.physics.validate import (
        TOLERANCE,
        check_accelerations,
        energy_drift,
        format_model_form,
        format_table,
        model_form,
    )

    study = None
    if args.study is not None:
        # the command's modules, imported when it runs: `--help` starts without them (module docstring)
        from stc_mujoco.resolve import load_study

        study = load_study(args.study, args.set)
    rows = check_accelerations(samples=args.samples, seed=args.seed)
    print(f"MuJoCo qacc vs analytical model (Eq. 2.2), {args.samples} random states and forces per set:")
    print(format_table(rows))
    worst = max(r.worst_abs for r in rows)
    drift = energy_drift()
    print(f"unforced 20 s RK4 at 1 ms: relative energy drift {drift:.2e}")
    ok = worst <= TOLERANCE
    print(f"worst absolute error {worst:.2e} {'<=' if ok else '>'} {TOLERANCE:g}: {'PASS' if ok else 'FAIL'}")
    form = None if study is None else model_form(study, samples=args.samples, seed=args.seed)
    if form is not None:  # a plant of yours: how far the paper's model is from it (a measurement, not a check)
        print(format_model_form(form))
    return 0 if ok else 1


def list_controllers(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.control.controllers import REGISTRY

    width = max(map(len, REGISTRY))
    for name, spec in REGISTRY.items():
        print(f"{name:<{width}}  {spec.description}")
    return 0


def _controllers(args, default, roots=()) -> list[str]:
    """The --controller names (each checked, `all` expanded), or the study's."""
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.config import ParameterError
    from stc_mujoco.control import registry

    if not args.controller:
        return list(default)
    try:
        return list(registry.expand(args.controller, roots=roots))
    except registry.UnknownController as exc:
        raise ParameterError("controller", exc.message, value=exc.name) from None


def _notes(study, names, engine: str, *, quiet: bool = False) -> str:
    """Say (`note: ...` on stderr, unless `quiet`) which of the user's laws in `names` run on numpy where
    the native engine was asked, and why; the engine their runs take."""
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.control.controllers import REGISTRY

    if engine != "native" or all(n in REGISTRY for n in names):
        return engine
    from stc_mujoco.sim import user_laws  # numba: only where a law of the user's is compiled

    notes = user_laws.notes(study, names)
    for note in notes if not quiet else ():
        print(f"note: {note}", file=sys.stderr)
    return "numpy" if notes else engine


def run(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.outputs import progress
    from stc_mujoco.outputs.textio import short
    from stc_mujoco.resolve import load_study
    from stc_mujoco.study.runs import run_controllers

    study = load_study(args.study, args.set)
    names = _controllers(args, study.controllers, roots=study.roots)
    engine = _notes(study, names, args.engine)
    guess = progress.run_estimate(study, names, record=not args.no_record, engine=engine)
    guess.check(args.yes)
    outs = run_controllers(
        study,
        names,
        out=args.out,
        plant=args.plant,
        record=not args.no_record,
        engine=args.engine,
        before=lambda: print(guess.line(), file=sys.stderr),
    )
    for out in outs:
        m = out.result.metrics
        fell = f", stopped at {out.result.fell:g} s ({out.result.fell_reason})" if out.result.fell is not None else ""
        print(
            f"{out.name}: mse {short(m['mse'])} rad^2, steady-state error {short(m['steady_state_error'])} rad, "
            f"u_max {short(m['u_max'])} N{fell} ({out.wall:.2f} s) -> {out.directory}"
        )
    return 0


def study(args) -> int:
    import time

    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.outputs import progress
    from stc_mujoco.parallel import cores
    from stc_mujoco.resolve import load_study
    from stc_mujoco.study.run import default_out, refresh_docs, refreshes_docs, run_study

    t0 = time.perf_counter()
    study = load_study(args.study, args.set)
    out = Path(args.out) if args.out is not None else default_out(study)
    options = _figure_options(args)
    engine = _notes(study, study.controllers, args.engine, quiet=args.quiet)
    guess = progress.study_estimate(study, engine=engine, cores=cores())
    guess.check(args.yes)
    if not args.quiet:
        print(guess.line(), file=sys.stderr)
    res = run_study(
        study,
        out=out,
        source=str(args.study),
        overrides=args.set,
        quiet=args.quiet,
        figures=options,
        engine=args.engine,
    )
    copied = refresh_docs(out) if options.is_default and refreshes_docs(study, out) else []
    if not args.quiet:
        fallen = [f"{n} (fell at {res.fell(n):g} s)" for n in res.names if res.fell(n) is not None]
        if fallen:
            print(f"warning: fell: {', '.join(fallen)}", file=sys.stderr)
        skipped = [p.filename for p in res.figures if not p.drawn]
        if skipped:
            print(f"skipped figures (see report.md): {', '.join(skipped)}", file=sys.stderr)
        if copied:
            print(f"refreshed {', '.join('docs/' + c for c in copied)}", file=sys.stderr)
        print(f"report: {out / 'report.md'}  ({time.perf_counter() - t0:.1f} s wall)", file=sys.stderr)
    return 0


def sweep(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.sweeps import plan, run

    sweep = plan.load(args.sweep, args.set, max_runs=args.max_runs)
    out = Path(args.out) if args.out else run.default_out(sweep)
    options = _figure_options(args)
    for warning in sweep.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    _notes(sweep.study, sweep.controllers, args.engine, quiet=args.quiet)
    try:
        run.run(
            sweep,
            out=out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            quiet=args.quiet,
            figures=options,
            engine=args.engine,
            yes=args.yes,
        )
    except run.Interrupted as stop:
        word, code = stopped()
        print(f"{word}: {stop.stored} of {stop.total} runs are in {stop.db}; continue with --resume", file=sys.stderr)
        return code
    return 0


def tune(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.tune import plan, run, seeds

    tune = plan.load(args.tune, args.set, trials=args.trials)
    out = Path(args.out) if args.out else run.default_out(tune)
    _notes(tune.study, tune.controllers, args.engine, quiet=args.quiet)
    many = seeds.parse(args.seeds) if args.seeds is not None else None
    options = dict(
        out=out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume,
        quiet=args.quiet,
        engine=args.engine,
        yes=args.yes,
    )
    try:
        if many is None:
            run.run(tune, **options)
        else:
            seeds.run(tune, many, **options)
    except run.Interrupted as stop:
        word, code = stopped()
        print(f"{word}: {stop.done} of {stop.total} trials are in {stop.db}; continue with --resume", file=sys.stderr)
        return code
    return 0


def bench(args) -> int:
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.config import Study
    from stc_mujoco.parallel import cores
    from stc_mujoco.resolve import resolve
    from stc_mujoco.sim.bench import bench

    threads = args.threads or cores()
    study = resolve(Study(horizon=args.horizon, integrator=args.integrator))
    (controller,) = _controllers(args, ["bst"])
    _notes(study, [controller], "native")
    plants = min(args.plants or args.batch, args.batch)
    print(
        f"bench: batch {args.batch} ({plants} distinct plants), {threads} threads, horizon {args.horizon:g} s, "
        f"{args.integrator}, physics {study.physics_dt * 1e3:g} ms, control {study.control_dt * 1e3:g} ms, "
        f"controller {controller}, loop on {min(args.loop_runs, args.batch)} runs",
        file=sys.stderr,
    )
    r = bench(
        study, batch=args.batch, threads=threads, controller=controller, loop_runs=args.loop_runs, plants=args.plants
    )
    print(f"bare     {r.bare:12,.0f} env-steps/s")
    print(
        f"stepwise {r.stepwise:12,.0f} env-steps/s  (stepwise/bare {r.stepwise / r.bare:.2f}: MuJoCo's own cost of "
        f"one rollout per control period)"
    )
    print(f"batched  {r.batched:12,.0f} env-steps/s  (the numpy engine, the oracle)")
    print(f"loop     {r.loop:12,.0f} env-steps/s")
    print(f"native   {r.native:12,.0f} env-steps/s  (the closed loop compiled: the default engine)")
    print(f"peer     {r.peer_s:12.3f} s per bst run  (the plain loop a user writes: mj_step, the law in Python math)")
    print(f"single   {r.single_s:12.3f} s per bst run  (the engine, trace and metrics)")
    print(f"single native {r.native_single_s:7.3f} s per bst run (the first in this process: {r.native_first_s:.2f} s)")
    print(
        f"analytic {r.analytic_s:12.3f} s per bst run  (the analytic plant, RK4 of Eq. 2.2, native; numpy "
        f"{r.analytic_numpy_s:.3f} s)"
    )
    print(
        f"{controller}: {r.own_native_s:.3f} s per run native (the first in this process: {r.own_first_s:.2f} s), "
        f"numpy {r.own_numpy_s:.3f} s; native/bst native {r.own_native_s / r.native_single_s:.2f}, "
        f"native/fl native {r.own_native_s / r.fl_native_s:.2f} (fl {r.fl_native_s:.3f} s)"
    )
    print(f"compiling the {args.batch} models once: {r.compile_s:.2f} s (not in the rates: models are cached)")
    print(f"peak memory {r.peak_mib:.0f} MiB")
    print(f"single/peer   {r.single_s / r.peer_s:.2f}")
    print(f"single native/peer {r.native_single_s / r.peer_s:.2f}")
    print(f"native/bare   {r.native / r.bare:.2f}")
    print(f"native/loop   {r.native / r.loop:.2f}")
    print(f"batched/bare  {r.batched / r.bare:.2f}")
    print(f"batched/loop  {r.batched / r.loop:.2f}")
    return 0


def _figure_options(args):
    """The figure options of --format, --dpi and --no-titles (`outputs.style.FigureOptions`)."""
    # the command's modules, imported when it runs: `--help` starts without them (module docstring)
    from stc_mujoco.outputs.style import FigureOptions

    return FigureOptions(formats=tuple(args.formats or ("png",)), dpi=args.dpi, titles=not args.no_titles)
