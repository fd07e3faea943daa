"""The report of a tune: `summary.md`, `summary.json`, `trials.csv`, the tuned study files and `figures/`.

Computed from the trials stored in the database (`run.Stream.results`); nothing here
simulates. Definitions (also written into summary.md):

- The **objective** of a set of gains is the worst case (or the mean) over the plant set of
  the objective metric; lower is better. The gains are **feasible** when no run of the set
  breaks a constraint (`Plan.score`); the optimiser minimises the objective of feasible
  gains and a penalty above every feasible value otherwise.
- The **best** trial of a controller is its feasible trial of lowest objective, or, when none
  is feasible, the trial of lowest mean violation (closest to the limits). Feasibility is the
  flag stored with each trial, never read from the size of a value. Ties go to the earlier
  trial. A trial is numbered by its slot (0, 1, ... in the controller's sequence): the same
  after any number of kills and resumes.
- A constraint **binds** at the best trial when its worst value over the plant set is within
  5 % of its bound: the optimum sits on that limit, and a looser limit would move it.
- A tuned gain is **at a bound** when it is within 1 % of its range (in its scale) of its low
  or high bound: the bounds of the tune file, not the plants, stopped it.
- **Ranking**: feasible gains first, by objective; then infeasible ones, by how far they
  break the constraints (mean violation).

`tuned.yaml` is a study file (accepted by `run`, `study` and `sweep`) with the best gains of
every controller: the shared gain blocks stay the base study's, and each controller's tuned
values are its own `gains.per_controller` entry (two controllers that read the same field,
smc.lam of every SMC law or super_twisting.* of smc-st and bst, keep different values).
Every controller also has its own study file `tuned/NAME.yaml`.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from stc_mujoco.analysis.criteria import describe
from stc_mujoco.analysis.metrics import METRIC_UNITS
from stc_mujoco.config import GAIN_BLOCKS
from stc_mujoco.control.registry import slug
from stc_mujoco.outputs.textio import csv_text, md_table, write_json, write_text
from stc_mujoco.outputs.textio import short as _num
from stc_mujoco.resolve import parse_study
from stc_mujoco.tune.figures import write_figures
from stc_mujoco.tune.plan import Plan, Score


def _best(trials: list[dict]) -> dict:
    """The best trial (see the module docstring): by the feasibility flag first, then by objective
    (feasible) or mean violation (infeasible), the earlier on ties."""
    return min(trials, key=lambda t: (*_rank_key(t["score"]), t["slot"]))


def _rank_key(score: dict):
    return (0, score["objective"]) if score["feasible"] else (1, score["violation"])


def summarize(plan: Plan, results: dict) -> dict:
    """The json-safe summary of a finished tune (see the module docstring)."""
    unit = METRIC_UNITS.get(plan.objective.metric, "")
    out = {
        "name": plan.name,
        "digest": plan.digest,
        "source": str(plan.source),
        "budget": plan.budget,
        "sampler": plan.sampler,
        "seed": plan.seed,
        "parallel": plan.parallel,
        "objective": {**plan.objective.model_dump(), "unit": unit},
        "constraints": plan.constraints.model_dump(),
        "plants": {
            "runs": len(plan.runs),
            "sampling": plan.sampling,
            "axes": [
                {"path": a.path, "nominal": a.nominal, "values": None if a.values is None else list(a.values)}
                for a in plan.axes
            ],
        },
        "controllers": {},
    }
    for cand in plan.candidates:
        res = results[cand.name]
        best = _best(res["trials"])
        base = res["baseline"]
        gains = []
        for g in cand.gains:
            value = best["params"][g.field]
            gains.append(
                {
                    "name": g.name,
                    "field": g.field,
                    "low": g.low,
                    "high": g.high,
                    "scale": "log" if g.log else "linear",
                    "default": cand.default(g, plan.study.gains),
                    "tuned": value,
                    "at_bound": g.at_bound(value),
                }
            )
        tuned = best["score"]
        improvement = None
        if tuned["objective"] and base["objective"] is not None:
            improvement = base["objective"] / tuned["objective"]
        out["controllers"][cand.name] = {
            "trials": len(res["trials"]),
            "feasible_trials": sum(t["score"]["feasible"] for t in res["trials"]),
            "best_trial": best["slot"],
            "gains": gains,
            "tuned": {**_brief(tuned), "binding": plan.binding(Score(tuned))},
            "defaults": {**_brief(base), "binding": plan.binding(Score(base))},
            "improvement": improvement,
        }
    names = list(plan.controllers)
    c = out["controllers"]
    out["ranking"] = {
        "tuned": sorted(names, key=lambda n: _rank_key(c[n]["tuned"])),
        "defaults": sorted(names, key=lambda n: _rank_key(c[n]["defaults"])),
    }
    return out


def _brief(score: dict) -> dict:
    return {k: score[k] for k in ("value", "objective", "feasible", "broken", "violation", "worst")}


# --- the tuned study files ----------------------------------------------------------------------------


def best_params(results: dict) -> dict[str, dict]:
    """controller -> the params (gain field -> value) of its best trial."""
    return {name: _best(res["trials"])["params"] for name, res in results.items()}


def own_gains(plan: Plan, params: dict[str, dict]) -> dict[str, dict]:
    """controller -> the gain blocks where its tuned gains differ from the base study's (its
    `gains.per_controller` entry): every controller keeps its own tuned values in one study file."""
    base = plan.study.gains.model_dump()
    out = {}
    for cand in plan.candidates:
        if cand.own:  # a user's controller: its gains are its own already (gains.custom)
            continue
        doc = cand.gains_with(plan.study.gains, params[cand.name]).model_dump()
        own = {}
        for block in GAIN_BLOCKS:
            diff = {f: v for f, v in doc[block].items() if base[block][f] != v}
            if diff:
                own[block] = diff
        if own:
            out[cand.name] = own
    return out


def study_doc(plan: Plan, gains: dict, names: list[str], *, name: str, description: str) -> dict:
    """The base study (after `set:`) with `gains` and `names` as its controllers, checked as a study."""
    doc = plan.study.model_dump(mode="json")
    doc.update(name=name, description=description, gains=gains, controllers=list(names))
    custom = doc["gains"]["custom"]
    for key in [k for k in custom if k not in names]:  # gains of a controller this file does not run
        del custom[key]
    parse_study(doc, source=f"tuned study {name}", roots=plan.study.roots)  # a valid study
    return doc


def _yaml(header: list[str], doc: dict) -> str:
    return "".join(f"# {line}\n" for line in header) + yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


def write_studies(out: Path, plan: Plan, results: dict) -> list[str]:
    """tuned.yaml (every controller, each with its own gains) and tuned/NAME.yaml; the controllers of tuned.yaml."""
    params = best_params(results)
    (out / "tuned").mkdir(parents=True, exist_ok=True)
    made = f"Written by `stc-mujoco tune {plan.source}` (tune {plan.name!r}, digest {plan.digest[:12]})."
    for cand in plan.candidates:
        gains = cand.gains_with(plan.study.gains, params[cand.name]).model_dump()
        doc = study_doc(
            plan,
            gains,
            [cand.name],
            name=f"{plan.name}-{cand.name}",
            description=f"{cand.name} with the gains tuned by tune {plan.name!r} (best of {plan.budget} trials).",
        )
        write_text(out / "tuned" / f"{slug(cand.name)}.yaml", _yaml([made, f"The best gains of {cand.name}."], doc))
    gains = plan.study.gains.model_dump(mode="json")
    gains["per_controller"] = own_gains(plan, params)
    for cand in plan.candidates:
        if cand.own:
            gains["custom"][cand.name] = cand.gains_with(plan.study.gains, params[cand.name]).custom[cand.name]
    names = [c.name for c in plan.candidates]
    header = [made, "Every controller below runs with the best gains the tune found for it (gains.per_controller)."]
    doc = study_doc(
        plan,
        gains,
        names,
        name=f"{plan.name}-tuned",
        description=f"The gains tuned by tune {plan.name!r} ({plan.budget} trials per controller).",
    )
    write_text(out / "tuned.yaml", _yaml(header, doc))
    return names


# --- trials.csv, summary.md -------------------------------------------------------------------------


def trials_csv(plan: Plan, results: dict) -> str:
    fields = sorted({g.field for c in plan.candidates for g in c.gains})
    header = ["controller", "trial", "value", "feasible", "objective", "broken"]
    header += ["worst_u_max", "worst_chattering_tv_steady", "worst_steady_state_error", "falls", *fields]
    rows = []
    for cand in plan.candidates:
        for t in results[cand.name]["trials"]:
            s = t["score"]
            w = s["worst"]
            rows.append(
                [cand.name, t["slot"], repr(s["value"]), int(s["feasible"])]
                + ["" if s["objective"] is None else repr(s["objective"]), ";".join(s["broken"])]
                + ["" if w[k] is None else repr(w[k]) for k in ("u_max", "chattering_tv_steady", "steady_state_error")]
                + [w["falls"]]
                + [repr(t["params"][f]) if f in t["params"] else "" for f in fields]
            )
    return csv_text(header, rows)


def write(out: Path, plan: Plan, results: dict) -> dict:
    """Every output of a finished tune under `out`; returns the summary."""
    out = Path(out)
    summary = summarize(plan, results)
    summary["tuned_yaml"] = {"controllers": write_studies(out, plan, results)}
    write_text(out / "trials.csv", trials_csv(plan, results))
    write_json(out / "summary.json", summary)
    figures = write_figures(out / "figures", plan, results, summary)
    write_text(out / "summary.md", markdown(plan, summary, [f.relative_to(out) for f in figures]))
    return summary


def _feas(s: dict) -> str:
    if s["feasible"]:
        return "yes"
    return "no: " + ", ".join(f"{k} on {n}" for k, n in s["broken"].items())


def _improvement(c: dict) -> str:
    """Defaults / tuned objective, where both sets of gains are feasible (else why not)."""
    if not c["defaults"]["feasible"]:
        return "n/a (defaults infeasible)"
    if not c["tuned"]["feasible"]:
        return "n/a (no feasible trial)"
    return "n/a" if c["improvement"] is None else f"x{c['improvement']:.3g}"


def _val(v) -> str:
    return "n/a" if v is None else f"{v:.4g}"


def markdown(plan: Plan, summary: dict, figures: list[Path]) -> str:
    obj = summary["objective"]
    unit = f" ({obj['unit']})" if obj["unit"] else ""
    what = f"{obj['over']}-case {obj['metric']}" if obj["over"] == "worst" else f"mean {obj['metric']}"
    study = plan.study
    n = len(plan.runs)
    lines = [f"# Tune `{plan.name}`", ""]
    if plan.description:
        lines += [plan.description.strip(), ""]
    axes = "; ".join(
        f"{a.label}: "
        + (", ".join(f"{v:.4g}" for v in a.values) if a.values is not None else f"[{a.low:g}, {a.high:g}]")
        for a in plan.axes
    )
    lines += [
        f"Tune file `{plan.source}`, digest `{summary['digest'][:12]}`. Every controller was tuned with the same "
        f"budget of {plan.budget} trials ({plan.sampler} sampler, seed {plan.seed}, {plan.parallel} trials asked "
        f"together), each trial one batch of the engine on the same {n} plants "
        f"({'a grid' if plan.sampling == 'grid' else 'drawn at random'}: {axes}"
        + (f"; {plan.repeats} seeds each" if plan.repeats > 1 else "")
        + f"). Horizon {study.horizon:g} s, control period {study.control_dt * 1e3:g} ms, {study.integrator}; every "
        "controller keeps the study's controller model while the plant varies.",
        "",
        f"**Objective**: the {what}{unit} over the {n} plants, lower is better. **Constraints** on every plant: "
        f"{describe(plan.constraints)} (the steady window is the last {study.steady_window:g} s). A trial that breaks "
        "one on any plant is infeasible. **Defaults**: the base study's gains on the same plants.",
        "",
        "## Tuned against defaults",
        "",
    ]
    rows = []
    for name in plan.controllers:
        c = summary["controllers"][name]
        t, d = c["tuned"], c["defaults"]
        binds = ", ".join(k for k, b in t["binding"].items() if b["binds"]) or "none"
        rows.append(
            [
                name,
                _num(t["objective"]),
                _feas(t),
                _num(d["objective"]),
                _feas(d),
                _improvement(c),
                binds,
                f"{_num(t['worst']['u_max'])} / {_num(d['worst']['u_max'])}",
                f"{c['feasible_trials']}/{c['trials']}",
            ]
        )
    lines.append(
        md_table(
            [
                "controller",
                f"tuned {obj['metric']}",
                "tuned feasible",
                f"defaults {obj['metric']}",
                "defaults feasible",
                "defaults / tuned",
                "binding constraints",
                "peak force tuned / defaults (N)",
                "feasible trials",
            ],
            rows,
        )
    )
    rank = summary["ranking"]
    c = summary["controllers"]
    label = lambda s: _num(s["objective"]) + ("" if s["feasible"] else " (infeasible)")  # noqa: E731
    lines += [
        "## Ranking",
        "",
        md_table(
            ["rank", "tuned", f"tuned {obj['metric']}", "defaults", f"defaults {obj['metric']}"],
            [
                [str(i + 1), a, label(c[a]["tuned"]), b, label(c[b]["defaults"])]
                for i, (a, b) in enumerate(zip(rank["tuned"], rank["defaults"]))
            ],
        ),
        "Feasible gains rank first, by objective; infeasible ones after, by how far they break the constraints.",
        "",
        "## Best gains",
        "",
    ]
    for name in plan.controllers:
        cc = c[name]
        lines += [f"### {name} (trial {cc['best_trial']})", ""]
        lines.append(
            md_table(
                ["gain", "field", "default", "tuned", "bounds", "at a bound"],
                [
                    [
                        g["name"],
                        f"gains.{g['field']}",
                        _val(g["default"]),
                        _val(g["tuned"]),
                        f"{g['low']:g} to {g['high']:g} ({g['scale']})",
                        g["at_bound"] or "no",
                    ]
                    for g in cc["gains"]
                ],
            )
        )
        lines.append(
            md_table(
                ["constraint", "bound", "worst over the plants, tuned", "ratio", "binds", "worst, defaults"],
                [
                    [
                        k,
                        f"{b['bound']:g}",
                        _val(b["worst"]),
                        "n/a" if b["ratio"] is None else f"{b['ratio']:.3f}",
                        "yes" if b["binds"] else "no",
                        _val(cc["defaults"]["binding"][k]["worst"]),
                    ]
                    for k, b in cc["tuned"]["binding"].items()
                ],
            )
        )
    tuned = summary["tuned_yaml"]
    lines += [
        "## Tuned study files",
        "",
        f"`tuned.yaml` runs {', '.join(tuned['controllers'])}, each with its own tuned gains "
        "(`gains.per_controller`; `stc-mujoco run tuned.yaml`, or as the base of a sweep). Each controller also has "
        "its own study file, `tuned/NAME.yaml`.",
        "",
        "## Definitions",
        "",
        "- A trial is feasible when no run breaks a constraint (a flag stored with each trial); the best trial is the "
        "feasible one of lowest objective, else the one of lowest mean violation. The optimiser is told the "
        "objective of a feasible trial (above 1e5 compressed below 2e5, in the same order) and 1e6 x (1 + the mean "
        "violation) of an infeasible one: a fall 10-20 (earlier is worse), a broken bound its relative excess (at "
        "most 10), a missing metric 10, a rail hit 1. So it ranks every feasible trial above every infeasible one, "
        "and is drawn toward the limits.",
        "- A constraint *binds* when the best trial's worst value over the plants is within 5 % of its bound; a gain "
        "is *at a bound* within 1 % of its range (in its scale) of the tune file's low or high.",
        "- Trials are reproducible: the same tune file and seed give the same trials in one process, with any "
        "`--workers`, on a Dask cluster and after a resume (see the README).",
    ]
    if figures:
        lines += ["", "## Figures", ""]
        lines += [f"- [`{f}`]({f})" for f in figures]
    return "\n".join(lines) + "\n"
