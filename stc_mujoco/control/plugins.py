"""The user's own controllers: `Definition`, the names `registry.register` keeps, and `module:attribute`
references. The lowest module of `control` (it imports none of the others): the registry and the
controllers read the user's code through it.

A definition is a `Definition` (see `stc_mujoco.define`): a law, its gains schema,
its sliding variable (or none) and whether it keeps memory. A study, sweep or tune file names
it either by a registered name or by `module:attribute`, the attribute a `Definition`.

Where a module is looked for, in order (`locate`): the folders of the files that name it
(`roots`, a study's `Study.roots`), the working directory, then the Python path (an installed
package). Finding it runs none of its code: `stc-mujoco check` only locates it (and reads the
file for the attribute's name). Running a study imports it (`resolve`): like a Python script,
a study file that names a module runs that module's code. The module (or its top-level
package) is loaded from the folder it was found in; while its own code runs, that folder is
first on `sys.path` (as a script's folder is, so it can import the modules beside it) and
taken off again after: nothing is added to `sys.path` for the rest of the process, so a
`./optuna.py` in the working directory never stands in for optuna.

Worker processes and Dask workers resolve a reference the same way, from the roots the task
carries (the same folders must hold the module there), and each task carries the
`fingerprint` (sha256 of the source) of the code it was planned with: a worker that finds
other source, or holds an older import of it, refuses the task in one line.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import importlib.machinery
import importlib.util
import re
import signal
import sys
import threading
from collections import namedtuple
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from pydantic import BaseModel

_REGISTERED: dict = {}
_REFERENCE = re.compile(r"^(?P<module>[A-Za-z_][\w]*(?:\.[A-Za-z_]\w*)*):(?P<attr>[A-Za-z_]\w*)$")
_IMPORT_LOCK = threading.Lock()
_LOADED: dict[str, str] = {}  # module name -> fingerprint of its source when this process imported it
MAX_PACKAGE_FILES = 500  # .py files of a package read for its fingerprint


def registered() -> dict:
    """name -> Definition of everything `register` added in this process."""
    return dict(_REGISTERED)


def store(name: str, definition: Definition) -> None:
    """Keep `definition` as `name` in this process (`registry.register` checks the name first)."""
    _REGISTERED[name] = definition


class UnknownController(ValueError):
    """A controller name the registry does not know; str(err) says what was expected."""

    def __init__(self, name, message: str):
        super().__init__(message)
        self.name, self.message = name, message

    def __reduce__(self):  # pickled by worker processes: rebuilt with both arguments
        return (type(self), (self.name, self.message))


@dataclass(frozen=True)
class Definition:
    """A controller of the user's own (see `define`)."""

    law: Callable
    gains: type[BaseModel] | None = None
    surface: Callable | None = None
    memory: bool = False
    description: str = ""
    name: str = ""

    def parameters(self, values: dict | None) -> NamedTuple:
        """The gains (schema defaults with `values` over them, validated) as the named tuple the law reads."""
        fields = {} if self.gains is None else self.gains(**(values or {})).model_dump()
        return namedtuple("Gains", list(fields))(*fields.values())  # empty for a law without gains


@dataclass(frozen=True)
class Location:
    """Where a `module:attribute` reference was found, without running it."""

    module: str
    attr: str
    file: Path  # the module's source (a package's __init__.py)
    root: Path | None  # the folder its top-level module or package was found in; None: the Python path

    @property
    def package_dir(self) -> Path | None:
        """The folder of the top-level package the module belongs to (None for a plain module)."""
        if "." not in self.module and self.file.name != "__init__.py":
            return None
        top = self.module.split(".")[0]
        for parent in self.file.parents:
            if parent.name == top:
                return parent
        return None


def _error(reference: str, message: str):
    return UnknownController(reference, message)


def _split(reference: str) -> tuple[str, str]:
    m = _REFERENCE.match(reference)
    if not m:
        raise _error(reference, f"expected a name or module:attribute (got {reference!r})")
    return m["module"], m["attr"]


def _folders(roots) -> list[Path]:
    """The folders a module is looked for in before the Python path: `roots`, then the working directory."""
    out: list[Path] = []
    for folder in (*roots, Path.cwd()):
        folder = Path(folder).resolve()
        if folder not in out:
            out.append(folder)
    return out


def _find(module: str, path: list[str] | None):
    """The spec of `module` (dotted) found on `path` (None: the Python path), its parents found
    the same way and never imported; None if it is not there."""
    parts = module.split(".")
    spec = None
    search = path
    for i in range(len(parts)):
        name = ".".join(parts[: i + 1])
        try:
            spec = importlib.machinery.PathFinder.find_spec(name, search)
        except (ImportError, ValueError, OSError):
            return None
        if spec is None:
            return None
        if i < len(parts) - 1:
            if spec.submodule_search_locations is None:
                return None  # a plain module has no submodules
            search = list(spec.submodule_search_locations)
    return spec


def locate(reference: str, roots=()) -> Location:
    """Find the module of `reference` (see the module docstring) and check, by reading its source,
    that it binds the attribute; runs none of its code. UnknownController says what is wrong."""
    module, attr = _split(reference)
    spec, root = None, None
    for folder in _folders(roots):
        spec = _find(module, [str(folder)])
        if spec is not None:
            root = folder
            break
    if spec is None:
        loaded = sys.modules.get(module)
        if loaded is not None and getattr(loaded, "__file__", None):
            spec = importlib.util.spec_from_file_location(module, loaded.__file__)
        else:
            spec = _find(module, None)
    if spec is None or not spec.origin or spec.origin in ("built-in", "frozen") or not Path(spec.origin).is_file():
        where = ", ".join(str(f) for f in _folders(roots))
        raise _error(reference, f"cannot find module {module!r} (looked in {where} and on the Python path)")
    loc = Location(module, attr, Path(spec.origin), root)
    if loc.file.suffix == ".py":
        _check_binds(reference, loc)
    return loc


def _check_binds(reference: str, loc: Location) -> None:
    """The attribute is bound at the top level of the module's source (a def, a class, an
    assignment, an import), or the module may bind names it does not spell out (`import *`,
    a module `__getattr__`)."""
    try:
        tree = ast.parse(loc.file.read_bytes(), filename=str(loc.file))
    except SyntaxError as exc:
        raise _error(
            reference, f"cannot read module {loc.module!r} ({loc.file}: SyntaxError at line {exc.lineno})"
        ) from None
    except (OSError, ValueError) as exc:
        raise _error(reference, f"cannot read module {loc.module!r} ({loc.file}: {exc})") from None
    names: set[str] = set()
    for node in _top_level(tree.body):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                names.update(n.id for n in ast.walk(t) if isinstance(n, ast.Name))
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                if alias.name == "*":
                    return
                names.add(alias.asname or alias.name.split(".")[0])
    if loc.attr in names or "__getattr__" in names:
        return
    if loc.file.name == "__init__.py" and (loc.file.parent / f"{loc.attr}.py").exists():
        raise _error(reference, f"{loc.module}.{loc.attr} is a module, expected a controller definition")
    raise _error(reference, f"module {loc.module!r} has no attribute {loc.attr!r} ({loc.file})")


def _top_level(body):
    """The statements of a module body, into `if`/`try`/`with` blocks (still the top level)."""
    for node in body:
        yield node
        for field in ("body", "orelse", "finalbody", "handlers"):
            inner = getattr(node, field, None)
            if isinstance(inner, list) and not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                yield from _top_level(inner)


def fingerprint(loc: Location) -> str:
    """sha256 (hex) of the module's source: the file, and every .py file of the top-level
    package it belongs to (up to `MAX_PACKAGE_FILES`), so an edit of the law changes it."""
    h = hashlib.sha256()
    files = [loc.file]
    package = loc.package_dir
    if package is not None:
        found = sorted(package.rglob("*.py"))
        if len(found) <= MAX_PACKAGE_FILES:
            files = found
    for f in files:
        try:
            data = f.read_bytes()
        except OSError:
            data = b""
        h.update(str(f.relative_to(package.parent) if package is not None else f.name).encode())
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def code_digests(names, roots=()) -> dict[str, str]:
    """reference -> `fingerprint` of each `module:attribute` name in `names` (registered and
    built-in names have none): what a sweep or tune database records of the user's code."""
    return {n: fingerprint(locate(n, roots)) for n in names if ":" in n and n not in _REGISTERED}


def resolve(reference: str, roots=(), *, expect: str | None = None):
    """The `Definition` a registered name or a `module:attribute` reference stands for; imports
    the module (its code runs). `expect`: the `fingerprint` the caller planned with (a worker's
    task): other source, or a module this process imported before the file changed, is refused."""
    if reference in _REGISTERED:
        return _REGISTERED[reference]
    if ":" not in reference:
        raise _error(
            reference,
            f"{reference!r} is not registered in this process (a name given to `register` exists only in the "
            "process that registered it: name the controller as module:attribute for worker processes)",
        )
    loc = locate(reference, roots)
    now = fingerprint(loc)
    if expect is not None and now != expect:
        raise _error(
            reference,
            f"{loc.file} is not the source this run was planned with (sha256 {now[:12]}, planned {expect[:12]}): "
            "every process must see the same version of the module",
        )
    module = _import(reference, loc)
    if _LOADED.get(loc.module, now) != now:
        raise _error(
            reference,
            f"{loc.file} changed after this process imported it: the law in memory is the older one "
            "(restart the process, e.g. the Dask workers)",
        )
    obj = getattr(module, loc.attr, None)
    if obj is None:
        raise _error(reference, f"module {loc.module!r} has no attribute {loc.attr!r}")
    if not isinstance(obj, Definition):
        raise _error(
            reference, f"{reference} is a {type(obj).__name__}, expected a controller definition (stc_mujoco.define)"
        )
    return obj


def _import(reference: str, loc: Location):
    """The module of `loc`, imported from where it was found (see the module docstring)."""
    with _IMPORT_LOCK:
        loaded = sys.modules.get(loc.module)
        if loaded is not None:
            have = getattr(loaded, "__file__", None)
            if have is not None and Path(have).resolve() != loc.file.resolve():
                raise _error(
                    reference,
                    f"a module {loc.module!r} from {have} is already imported in this process, not {loc.file}",
                )
            return loaded
        added = str(loc.root) if loc.root is not None and str(loc.root) not in sys.path else None
        if added is not None:
            sys.path.insert(0, added)  # while the user's code runs, as for a script: taken off below
        try:
            module = importlib.import_module(loc.module)
        except KeyboardInterrupt:
            if not own_interrupt():
                raise
            raise _error(reference, f"importing {loc.module!r} raised KeyboardInterrupt") from None
        except SystemExit as exc:
            raise _error(
                reference, f"importing {loc.module!r} called sys.exit({exc.code!r}): a module must not exit"
            ) from None
        except Exception as exc:  # ImportError, or the user's module failing on import: one line
            why = (str(exc).splitlines() or [type(exc).__name__])[0]
            raise _error(reference, f"cannot import {loc.module!r} ({type(exc).__name__}: {why})") from None
        finally:
            if added is not None:
                try:
                    sys.path.remove(added)
                except ValueError:  # the user's code took it off itself
                    pass
        have = getattr(module, "__file__", None)
        if have is not None and Path(have).resolve() != loc.file.resolve():
            raise _error(reference, f"importing {loc.module!r} found {have}, not {loc.file}")
        _LOADED[loc.module] = fingerprint(loc)
        return module


def own_interrupt() -> bool:
    """Whether a KeyboardInterrupt here is the user's code's own and not Ctrl-C: off the main
    thread (a Dask worker's) or where SIGINT is ignored (a worker process), no signal raises one."""
    return threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) in (
        signal.SIG_IGN,
        None,
    )
