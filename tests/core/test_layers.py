"""The import graph of the package: no import cycle, and every layer imports only the layers below it.

Read from the source (every import, at module level or in a function; `TYPE_CHECKING` blocks
left out): an import hidden in a function is still an edge of the graph. `KNOWN` lists what was
found when this test was written and is someone's task to remove; nothing may be added to it.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

from helpers import ROOT

PACKAGE = ROOT / "stc_mujoco"
# What each layer must not import (packages of stc_mujoco): imports run downward only,
# cli -> study, sweeps, tune -> sim -> resolve -> physics, control -> config; analysis, report and outputs
# are used by the layers above and never call back into a simulation.
ABOVE = ("study", "sweeps", "tune", "cli", "api", "__main__")
BANNED = {
    # the schema: the bottom layer; what needs the model or the registry is `resolve`'s (the layer above it)
    "config": ("control", "physics", "resolve", "sim", "analysis", "report", "outputs", *ABOVE),
    "resolve": ("sim", "analysis", "report", "outputs", *ABOVE),
    "physics": ("sim", "analysis", "report", "outputs", *ABOVE),
    "control": ("sim", "analysis", "report", "outputs", *ABOVE),
    "sim": ("report", "outputs", *ABOVE),
    "analysis": ("sim", "report", *ABOVE),
    "report": ("sim", *ABOVE),
    "outputs": ("sim", *ABOVE),
    "study": ("sweeps", "tune", "cli", "api", "__main__"),
    "sweeps": ("study", "report", "tune", "cli", "api", "__main__"),
}
KNOWN_CYCLES: list[set[str]] = []  # issue 22 removed the last one (config <-> control, physics); none may come back
KNOWN_UPWARD: set[tuple[str, str]] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = p.relative_to(PACKAGE).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


@functools.cache
def graph() -> dict[str, set[str]]:
    """module -> the package's modules it imports (names relative to stc_mujoco; "" is the package). Read
    once for the tests of this file (they only read it)."""
    mods = _modules()
    out = {}
    for name, path in mods.items():
        tree = ast.parse(path.read_text())
        skip = {
            id(n)
            for node in ast.walk(tree)
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            for n in ast.walk(node)
        }
        found = set()
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for t in targets:
                if t == "stc_mujoco" or t.startswith("stc_mujoco."):
                    t = t.removeprefix("stc_mujoco").lstrip(".")
                    while t and t not in mods:
                        t = t.rpartition(".")[0]
                    if t != name and t in mods:
                        found.add(t)
        out[name] = found
    return out


def cycles(g: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in g:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    found = cycles(graph())
    assert [c for c in found if c not in KNOWN_CYCLES] == []


def test_imports_run_downward():
    bad = []
    for mod, deps in graph().items():
        banned = BANNED.get(mod.split(".")[0], ())
        for d in deps:
            if d.split(".")[0] in banned and (mod, d) not in KNOWN_UPWARD:
                bad.append((mod, d))
    assert bad == []


def test_the_report_model_knows_nothing_of_markdown_and_the_renderer_only_the_model():
    g = graph()
    assert g["report.model"] == set()
    assert g["outputs.report"] == {"report.model", "outputs.textio"}
    assert all(not d.startswith("outputs") or d == "outputs.textio" for m in g if m.startswith("report") for d in g[m])


def test_the_graph_sees_imports_in_functions():
    g = graph()
    assert "outputs.recording" in g["study.run"]  # imported inside the task that writes compare.rrd
    assert cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [{"a", "b"}]


def function_imports(package: Path = PACKAGE) -> list[tuple[str, int, str, bool]]:
    """(file, line, module, said why) of every import of the package's own modules inside a function: said
    why where its line has a comment, or the comment line right above the block of imports it is in."""
    out = []
    for path in sorted(package.rglob("*.py")):
        text = path.read_text()
        lines = text.splitlines()
        for fn in ast.walk(ast.parse(text)):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                elif isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                else:
                    continue
                if not any(n == "stc_mujoco" or n.startswith("stc_mujoco.") for n in names):
                    continue
                i = node.lineno - 1
                said = "#" in "".join(lines[i : node.end_lineno])
                while not said and i > 0 and lines[i - 1].strip().startswith(("from ", "import ")):
                    i -= 1  # up the block of imports this one is in
                said = said or lines[i - 1].strip().startswith("#")
                out.append((str(path.relative_to(package.parent)), node.lineno, names[0], said))
    return out


def test_an_import_of_the_package_inside_a_function_says_why():
    """Function-level imports are for what is heavy to import (matplotlib, rerun, optuna, dask, numba, scipy,
    or the start-up of the command line): each says so in a comment, on its line or above its block."""
    assert [f"{f}:{n} {m}" for f, n, m, said in function_imports() if not said] == []


def test_the_function_imports_are_found_and_a_bare_one_is_refused(tmp_path):
    found = {(f, m) for f, _, m, _ in function_imports()}
    assert ("stc_mujoco/sim/engine.py", "stc_mujoco.sim") in found  # numba's native loop, on its first run
    # the rule on both sides: a comment on the line or above the block says why; none, it does not
    src = (
        "def f():\n    import os\n    from stc_mujoco import x\n\n\ndef g():\n    # why\n    from stc_mujoco import y\n"
    )
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "probe.py").write_text(src)
    assert [(n, s) for _, n, _, s in function_imports(tmp_path / "pkg")] == [(3, False), (8, True)]
