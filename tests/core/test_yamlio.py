"""The YAML layer (stc_mujoco.yamlio) on real files and the real command line: YAML 1.2
numbers, the limits (alias expansion, depth, size) in bounded time and memory, duplicate
keys, lone surrogates, --set values as data, and a property test of the grammar."""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import time

import pytest
from helpers import PAPER, ROOT, examples
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stc_mujoco import yamlio
from stc_mujoco.config import ConfigError, Study, apply_overrides, parse, read_yaml, split_override
from stc_mujoco.resolve import load_study
from stc_mujoco.sweeps import plan as sweep


def load(text: str):
    return yamlio.load(text, source="f")


# --- YAML 1.2 scalars --------------------------------------------------------------------

SCALARS = {
    # floats as a user writes them (YAML 1.1 / PyYAML read the first five as strings)
    "1e-3": 0.001,
    "5E2": 500.0,
    "1e-05": 1e-05,
    "1e+3": 1000.0,
    "-2e-12": -2e-12,
    "1.0e-3": 0.001,
    "0.5": 0.5,
    ".5": 0.5,
    "+.5": 0.5,
    "1.": 1.0,
    "-0.0": -0.0,
    ".inf": math.inf,
    "-.Inf": -math.inf,
    "+.INF": math.inf,
    # integers: decimal (leading zeros too), 0o, 0x
    "0": 0,
    "-7": -7,
    "+7": 7,
    "010": 10,
    "0o17": 15,
    "0x1F": 31,
    # booleans: true/false only; yes/no/on/off are strings (YAML 1.2)
    "true": True,
    "True": True,
    "FALSE": False,
    "yes": "yes",
    "no": "no",
    "on": "on",
    "off": "off",
    "y": "y",
    # null
    "~": None,
    "null": None,
    "NULL": None,
    "": None,
    # YAML 1.1 forms that are strings in YAML 1.2
    "1_000": "1_000",
    "0b101": "0b101",
    "1:30": "1:30",
    "2001-12-14": "2001-12-14",
    "1e": "1e",
    "e3": "e3",
    ".": ".",
    "'1e-3'": "1e-3",
    '"010"': "010",
}


@pytest.mark.parametrize("text", list(SCALARS))
def test_plain_scalars_resolve_by_the_yaml_1_2_core_schema(text):
    got = load(f"v: {text}\n")["v"]
    want = SCALARS[text]
    assert got == want and type(got) is type(want), (text, got)
    if isinstance(want, float):
        assert math.copysign(1, got) == math.copysign(1, want)


def test_nan_is_a_float_and_the_schema_refuses_it():
    assert math.isnan(load("v: .nan")["v"])
    with pytest.raises(ConfigError, match=r"^s: horizon: expected a finite number \(got nan\)$"):
        parse(Study, load("horizon: .NaN"), source="s")


def test_a_study_written_with_exponents_loads_as_numbers(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("horizon: 5E0\ngains:\n  bst:\n    c2: 1e-05\nplant: {pole_mass: 1e-1, force_limit: 1e+3}\n")
    s = load_study(f)
    assert (s.horizon, s.gains.bst.c2, s.plant.pole_mass, s.plant.force_limit) == (5.0, 1e-05, 0.1, 1000.0)


def test_yes_and_no_stay_strings(tmp_path, run_cli):
    f = tmp_path / "s.yaml"
    f.write_text("name: no\ndescription: yes\n")
    s = load_study(f)
    assert (s.name, s.description) == ("no", "yes")
    f.write_text("horizon: yes\n")
    r = run_cli("check", f)
    assert (r.returncode, r.stderr) == (2, f"error: {f}: horizon: expected a number (got 'yes')\n")


def test_merge_keys_are_not_yaml_1_2(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("base: &b {horizon: 2}\n<<: *b\n")
    assert read_yaml(f) == {"base": {"horizon": 2}, "<<": {"horizon": 2}}


def test_aliases_within_the_limits_load_as_independent_copies():
    doc = load("a: &x {k: [1, 2]}\nb: *x\n")
    assert doc == {"a": {"k": [1, 2]}, "b": {"k": [1, 2]}}
    assert doc["a"] is not doc["b"] and doc["a"]["k"] is not doc["b"]["k"]


# --- bad files through the real command line: one exact line, exit 2 ----------------------


def alias_bomb(levels: int, width: int) -> str:
    """The 'billion laughs': level i is a list of `width` aliases of level i - 1."""
    lines = ["a0: &a0 [" + ", ".join(['"lol"'] * width) + "]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


NODES = f"expected at most {yamlio.MAX_NODES} values in all, aliases expanded (got more)"
BAD = {
    "alias-bomb": (alias_bomb(9, 9), f"line 6: {NODES}"),
    "self-alias": (
        "a: &a [*a]\n",
        "line 1: alias *a inside the value of its own anchor (recursive structures are not allowed)",
    ),
    "self-alias-map": (
        "plant: &p {x: *p}\n",
        "line 1: alias *p inside the value of its own anchor (recursive structures are not allowed)",
    ),
    "undefined-alias": ("horizon: *h\n", "line 1: alias *h has no anchor &h before it"),
    "anchor-twice": ("a: &x 1\nb: &x 2\n", "line 2: anchor &x defined twice (first at line 1)"),
    "deep-flow": ("plant: " + "[" * 2000 + "]" * 2000 + "\n", "line 1: nested more than 64 levels deep"),
    "deep-block": ("".join(" " * i + f"k{i}:\n" for i in range(100)), "line 64: nested more than 64 levels deep"),
    "deep-by-alias": (
        "a: &a " + "[" * 40 + "]" * 40 + "\nb: " + "[" * 30 + "*a" + "]" * 30 + "\n",
        "line 2: nested more than 64 levels deep (with alias *a)",
    ),
    "long-integer": (
        "name: x\nseed: " + "9" * 5000 + "\n",
        "line 2: expected an integer of at most 4300 digits (got 5000 digits)",
    ),
    "long-hex": (
        "seed: 0x" + "f" * 4301 + "\n",
        "line 1: expected an integer of at most 4300 digits (got 4301 digits)",
    ),
    "float-overflow": ("horizon: 1e400\n", "horizon: expected a finite number (got inf)"),
    "negative-inf": ("plant:\n  gravity: -.inf\n", "plant.gravity: expected a finite number (got -inf)"),
    "lone-surrogate": ('name: "ab\\uDC80"\n', "name: expected text that can be written as UTF-8 (got 'ab\\udc80')"),
    "surrogate-in-list": (
        'controllers: [fl, "\\udc80"]\n',
        "controllers[1]: expected text that can be written as UTF-8 (got '\\udc80')",
    ),
    "surrogate-key": ('"\\ud800x": 1\n', "line 1: a key: expected text that can be written as UTF-8 (got '\\ud800x')"),
    "duplicate-key": ("horizon: 2\nplant: {}\nhorizon: 3\n", "line 3: duplicate key 'horizon' (first at line 1)"),
    "duplicate-nested": (
        "plant:\n  pole_mass: 1\n  cart_mass: 1\n  pole_mass: 2\n",
        "line 4: duplicate key 'pole_mass' (first at line 2)",
    ),
    "duplicate-flow": ("initial: {theta: 0.1, theta: 0.2}\n", "line 1: duplicate key 'theta' (first at line 1)"),
    "duplicate-int-key": ("x:\n  1: a\n  1.0: b\n", "line 3: duplicate key 1.0 (first at line 2)"),
    "list-key": ("? [a, b]\n: 1\n", "line 1: expected a plain key such as a name (got a list)"),
    "binary-tag": (
        "name: !!binary aGVsbG8=\n",
        "line 1: unsupported tag !!binary (expected plain YAML: mappings, lists, strings, numbers, true/false, null)",
    ),
    "python-tag": (
        "name: !!python/object/apply:os.system [ls]\n",
        "line 1: unsupported tag !!python/object/apply:os.system (expected plain YAML: mappings, lists, strings, "
        "numbers, true/false, null)",
    ),
    "timestamp-tag": (
        "name: !!timestamp 2001-12-14\n",
        "line 1: unsupported tag !!timestamp (expected plain YAML: mappings, lists, strings, numbers, true/false, "
        "null)",
    ),
    "bad-int-tag": ("seed: !!int 1_000\n", "line 1: expected an integer after !!int (got '1_000')"),
    "two-documents": ("horizon: 2\n---\nhorizon: 3\n", "line 2: expected one YAML document (got a second one)"),
    "nul-character": ("name: a\x00b\n", "line 1: unacceptable character #x0000 (special characters are not allowed)"),
    "timing-overflow": (
        "physics_dt: 5e-324\n",
        "physics_dt: must be >= 1e-06 (got 5e-324)",
    ),
    "horizon-overflow": (
        "horizon: 1e308\n",
        "horizon: must be at most 1,000,000 control periods of 0.001 s (1000 s) (got 1e+308)",
    ),
    "substeps-bound": (
        "physics_dt: 1e-6\ncontrol_dt: 11\nhorizon: 11\n",
        "control_dt: must be at most 10,000,000 physics steps (got 11.0)",
    ),
    "horizon-below-one-period": (
        "horizon: 1e-10\n",
        "horizon: must be a whole multiple of control_dt (0.001) (got 1e-10)",
    ),
    "number-as-key": ("plant:\n  1.5: 2\n", 'plant."1.5": expected a field name (a string) as the key (got 1.5)'),
    "huge-int-for-a-float": ("horizon: " + "9" * 400 + "\n", "horizon: expected a number (got " + "9" * 77 + "...)"),
}


def assert_one_line(r, expected: str):
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.endswith("\n"), r.stderr[-2000:]
    assert r.stderr[:-1] == expected


@pytest.mark.parametrize("case", list(BAD))
def test_bad_yaml_is_one_exact_line_exit_2(case, tmp_path, run_cli):
    text, message = BAD[case]
    f = tmp_path / f"{case}.yaml"
    f.write_text(text)
    assert_one_line(run_cli("check", f), f"error: {f}: {message}")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f.name]  # nothing written


def test_the_alias_bomb_line_is_where_the_count_passes_the_limit():
    # a0 has 10 values, a_i has 1 + 9 * size(a_{i-1}): 10, 91, 820, 7381, 66430, 597871
    sizes = [10]
    for _ in range(8):
        sizes.append(1 + 9 * sizes[-1])
    totals = [sum(sizes[: i + 1]) + i + 1 for i in range(9)]  # + one key per line
    assert next(i + 1 for i, t in enumerate(totals) if t > yamlio.MAX_NODES) == 6
    with pytest.raises(ConfigError, match="^f: line 6: expected at most 100000 values"):
        load(alias_bomb(9, 9))


def test_bad_bytes_and_odd_files_are_one_line(tmp_path, run_cli):
    latin = tmp_path / "latin.yaml"
    latin.write_bytes(b"name: ok\ndescription: caf\xe9\n")
    assert_one_line(run_cli("check", latin), f"error: {latin}: line 2: expected UTF-8 text (got byte 0xe9)")
    assert_one_line(run_cli("check", tmp_path), f"error: {tmp_path}: is a directory, expected a YAML file")
    assert_one_line(
        run_cli("check", "/dev/zero"), "error: /dev/zero: expected a regular YAML file (got a character device)"
    )
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    assert_one_line(run_cli("check", fifo, timeout=30), f"error: {fifo}: expected a regular YAML file (got a FIFO)")


def test_file_size_limit_is_exact(tmp_path):
    f = tmp_path / "s.yaml"
    head = "horizon: 2\n#"
    f.write_text(head + "x" * (yamlio.MAX_BYTES - len(head) - 1) + "\n")
    assert f.stat().st_size == yamlio.MAX_BYTES
    assert read_yaml(f) == {"horizon": 2}
    f.write_text(head + "x" * (yamlio.MAX_BYTES - len(head)) + "\n")
    with pytest.raises(ConfigError) as err:
        read_yaml(f)
    assert str(err.value) == f"{f}: expected a YAML file of at most 1048576 bytes (got 1048577 bytes)"


def test_a_bom_is_allowed(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_bytes(b"\xef\xbb\xbfhorizon: 2\n")
    assert read_yaml(f) == {"horizon": 2}


def test_sweep_file_duplicate_axes_and_exponent_values(tmp_path, run_cli):
    f = tmp_path / "s.yaml"
    f.write_text(f"base: {PAPER}\naxes:\n  pole_mass: [x1, x2]\ncontrollers: [bst]\naxes:\n  gravity: [x1]\n")
    assert_one_line(
        run_cli("sweep", f, "--out", tmp_path / "out"), f"error: {f}: line 5: duplicate key 'axes' (first at line 2)"
    )
    assert not (tmp_path / "out").exists()
    f.write_text(
        f"base: {PAPER}\nset: {{gains.bst.c2: 1e-12, horizon: 5E-1}}\ncontrollers: [bst]\n"
        "axes:\n  noise_theta: [0, 1e-3, 2E-3]\n"
    )
    plan = sweep.load(f)
    assert plan.study.gains.bst.c2 == 1e-12 and plan.study.horizon == 0.5
    assert plan.axes[0].values == (0, 0.001, 0.002)
    assert sweep.load(f, ["gains.bst.c2=3e-3"]).study.gains.bst.c2 == 0.003


# --- bounded time and memory: a child process under RLIMIT_AS and a timeout ---------------

LIMIT_AS = 1536 << 20


def bounded_cli(*args, timeout=60):
    """The real command line with its address space capped at 1.5 GB; returns (result, seconds)."""

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (LIMIT_AS, LIMIT_AS))

    t0 = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "stc_mujoco", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=timeout,
        preexec_fn=cap,
    )
    return r, time.perf_counter() - t0


HOSTILE = {
    "bomb-9": (alias_bomb(9, 9), f"line 6: {NODES}"),
    "bomb-10": (alias_bomb(10, 10), f"line 5: {NODES}"),
    "self-alias": (
        "a: &a [*a, *a]\n",
        "line 1: alias *a inside the value of its own anchor (recursive structures are not allowed)",
    ),
    "nesting-2000": ("a: " + "[" * 2000 + "]" * 2000 + "\n", "line 1: nested more than 64 levels deep"),
    "nesting-1MiB": ("a: " + "[" * 524_000 + "]" * 524_000 + "\n", "line 1: nested more than 64 levels deep"),
    "flat-1MiB": ("a: [" + "1," * 524_000 + "1]\n", f"line 1: {NODES}"),
    "wide-mapping": ("".join(f"k{i}: {i}\n" for i in range(60_000)), f"line 50000: {NODES}"),
}


def test_paper_study_loads_under_the_memory_cap():
    r, _ = bounded_cli("check", PAPER)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("case", list(HOSTILE))
def test_hostile_yaml_is_refused_in_bounded_time_and_memory(case, tmp_path):
    text, message = HOSTILE[case]
    f = tmp_path / f"{case}.yaml"
    f.write_text(text)
    assert f.stat().st_size <= yamlio.MAX_BYTES
    r, seconds = bounded_cli("check", f)
    assert_one_line(r, f"error: {f}: {message}")
    assert seconds < 30


@pytest.mark.parametrize("what", ["dev-zero", "big-file", "fifo"])
def test_huge_or_endless_files_are_refused_in_bounded_time_and_memory(what, tmp_path):
    if what == "dev-zero":
        f, message = "/dev/zero", "expected a regular YAML file (got a character device)"
    elif what == "big-file":
        f = tmp_path / "big.yaml"
        with open(f, "wb") as out:
            out.truncate(3 << 30)  # 3 GiB, sparse: more than the whole address space allowed
        message = f"expected a YAML file of at most 1048576 bytes (got {3 << 30} bytes)"
    else:
        f = tmp_path / "fifo.yaml"
        os.mkfifo(f)
        message = "expected a regular YAML file (got a FIFO)"
    r, seconds = bounded_cli("check", f, timeout=30)
    assert_one_line(r, f"error: {f}: {message}")
    assert seconds < 30


# --- --set values and overrides as data -------------------------------------------------


def test_set_values_are_read_as_yaml_1_2(run_cli):
    s = load_study(PAPER, ["gains.bst.c2=1e-12", "horizon=5E0", "controllers=[fl, bst]", "name=yes"])
    assert (s.gains.bst.c2, s.horizon, s.controllers, s.name) == (1e-12, 5.0, ["fl", "bst"], "yes")
    r = run_cli("check", PAPER, "--set", "horizon=1e+1", "--set", "control_dt=2e-3")
    assert r.returncode == 0, r.stderr
    assert "10 s: 5000 control periods of 2 ms" in r.stdout


SPLIT = {
    "horizon=1e-3": ("horizon", 0.001),
    " plant.force_limit = 20": ("plant.force_limit", 20),
    "plant.force_limit=": ("plant.force_limit", None),
    "name=no": ("name", "no"),
    "name=a=b": ("name", "a=b"),
    "controllers=[fl, bst]": ("controllers", ["fl", "bst"]),
    "name=[fl": ("name", "[fl"),  # not YAML at all: the text itself
    "plant={pole_mass: 2e-1}": ("plant", {"pole_mass": 0.2}),
}


@pytest.mark.parametrize("text", list(SPLIT))
def test_split_override(text):
    assert split_override(text) == SPLIT[text]


SPLIT_BAD = {  # an override is the command line's (`set`), not a file's
    "horizon": "set: 'horizon': expected FIELD=VALUE, e.g. horizon=5",
    "horizon 3": "set: 'horizon 3': expected FIELD=VALUE, e.g. horizon=5",
    "=3": "set: '=3': expected FIELD=VALUE, e.g. horizon=5",
    "plant..x=1": (
        "set: 'plant..x=1': expected a dotted field name such as plant.pole_mass, a part with dots in double quotes: "
        "gains.custom.\"mylab.laws:pd_ff\".kp (got 'plant..x')"
    ),
    "plant={a: 1, a: 2}": "set: plant: duplicate key 'a'",
    'name="\\udc80"': "set: name: expected text that can be written as UTF-8 (got '\\udc80')",
    # a byte of argv that is not UTF-8 (Python decodes argv with surrogateescape)
    "name=\udcff": "set: name: expected text that can be written as UTF-8 (got '\\udcff')",
    "name=[\udcff": "set: name: expected text that can be written as UTF-8 (got '[\\udcff')",
    "seed=" + "1" * 4301: "set: seed: expected an integer of at most 4300 digits (got 4301 digits)",
    "plant=&a [*a]": "set: plant: alias *a inside the value of its own anchor (recursive structures are not allowed)",
    "plant=!!binary aGVsbG8=": (
        "set: plant: unsupported tag !!binary (expected plain YAML: mappings, lists, strings, numbers, true/false, null)"
    ),
}


@pytest.mark.parametrize("text", list(SPLIT_BAD))
def test_split_override_refuses_in_one_line(text):
    with pytest.raises(ConfigError) as err:
        split_override(text)
    assert str(err.value) == SPLIT_BAD[text]


def test_apply_overrides_takes_pairs_as_data_and_copies():
    doc = {"plant": {"pole_mass": 0.1}, "controllers": ["fl"]}
    value = {"cart_mass": 2.0}
    out = apply_overrides(doc, [("plant", value), ("plant.pole_mass", 1e-12), ("seed", 3)], source="f")
    assert out == {"plant": {"cart_mass": 2.0, "pole_mass": 1e-12}, "controllers": ["fl"], "seed": 3}
    assert doc == {"plant": {"pole_mass": 0.1}, "controllers": ["fl"]} and value == {"cart_mass": 2.0}
    assert out["controllers"] is not doc["controllers"]
    # the FIELD=VALUE strings of before still work, mixed with pairs
    assert apply_overrides(doc, ["horizon=1e-1", ("seed", 1)], source="f") == {**doc, "horizon": 0.1, "seed": 1}


def test_apply_overrides_refuses_what_is_not_plain_bounded_data():
    def refused(pairs, message):
        with pytest.raises(ConfigError) as err:
            apply_overrides({"plant": {}, "controllers": ["fl"]}, pairs, source="f")
        assert str(err.value) == message

    refused([("horizon", (1, 2))], "f: horizon: expected a plain YAML value (got tuple)")
    refused([("plant.x", {"y": object()})], "f: plant.x.y: expected a plain YAML value (got object)")
    loop: list = []
    loop.append(loop)
    refused([("controllers", loop)], "f: controllers" + "[0]" * 63 + ": nested more than 64 levels deep")
    refused(
        [("controllers", list(range(yamlio.MAX_NODES)))], "f: controllers[99999]: expected at most 100000 values in all"
    )
    refused([("controllers.x", 1)], "f: controllers.x: cannot set a field inside 'controllers' (not a mapping)")
    refused(
        [("a..b", 1)],
        "f: a..b: expected a dotted field name such as plant.pole_mass, a part with dots in double quotes: "
        "gains.custom.\"mylab.laws:pd_ff\".kp (got 'a..b')",
    )
    refused(
        [(3, 1)],
        "f: 3: expected a dotted field name such as plant.pole_mass, a part with dots in double quotes: "
        'gains.custom."mylab.laws:pd_ff".kp (got 3)',
    )


def test_sweep_set_values_reach_the_study_as_data(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(
        f"base: {PAPER}\nset:\n  plant: {{pole_mass: 1e-1, force_limit: .inf}}\n"
        "controllers: [bst]\naxes:\n  gravity: [x1]\n"
    )
    with pytest.raises(ConfigError) as err:
        sweep.load(f)
    assert str(err.value) == f"{f}: set: plant.force_limit: expected a finite number (got inf)"


def test_parse_turns_an_arithmetic_error_of_a_validator_into_one_line():
    from pydantic import BaseModel, model_validator

    class Fragile(BaseModel):
        x: float

        @model_validator(mode="after")
        def _check(self):
            round(self.x)
            return self

    with pytest.raises(ConfigError) as err:
        parse(Fragile, {"x": math.inf}, source="f")
    assert str(err.value) == "f: a value out of range (OverflowError: cannot convert float infinity to integer)"


# --- property tests of the grammar -------------------------------------------------------

KEY = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True)


@st.composite
def number(draw):
    """(text, value): a YAML 1.2 core-schema int or float as a user could write it."""
    sign = draw(st.sampled_from(["", "-", "+"]))
    if draw(st.booleans()):
        digits = draw(st.from_regex(r"[0-9]{1,25}", fullmatch=True))
        return sign + digits, int(sign + digits)
    whole = draw(st.from_regex(r"[0-9]{0,6}", fullmatch=True))
    frac = draw(st.one_of(st.none(), st.from_regex(r"[0-9]{0,6}", fullmatch=True)))
    if not whole and not frac:
        whole = "1"
    mantissa = whole + ("" if frac is None else "." + frac)
    if not whole:
        mantissa = "." + frac
    exp = draw(
        st.one_of(st.none(), st.tuples(st.sampled_from("eE"), st.sampled_from(["", "-", "+"]), st.integers(0, 330)))
    )
    if exp is None and frac is None:
        exp = ("e", "-", 5)  # otherwise it is an integer
    text = sign + mantissa + ("" if exp is None else f"{exp[0]}{exp[1]}{exp[2]:0{draw(st.integers(1, 3))}d}")
    return text, float(text)


SPECIAL = st.sampled_from(
    [
        ("true", True),
        ("False", False),
        ("TRUE", True),
        ("null", None),
        ("~", None),
        ("yes", "yes"),
        ("off", "off"),
        ("1_000", "1_000"),
        ("0x1f", 31),
        ("0o7", 7),
        ("1:30", "1:30"),
        (".inf", math.inf),
        ("-.inf", -math.inf),
    ]
)
QUOTED = st.text(st.characters(max_codepoint=0xFFFF, exclude_categories=("Cs",)), max_size=12).map(
    lambda s: (json.dumps(s), s)
)
SCALAR = st.one_of(
    number(), SPECIAL, QUOTED, KEY.filter(lambda k: k not in ("null", "true", "false", "y")).map(lambda k: (k, k))
)


def node(depth: int = 0):
    if depth >= 3:
        return SCALAR
    child = node(depth + 1)
    return st.one_of(
        SCALAR,
        st.lists(child, max_size=4).map(
            lambda items: ("[" + ", ".join(t for t, _ in items) + "]", [v for _, v in items])
        ),
        st.dictionaries(KEY, child, max_size=4).map(
            lambda d: ("{" + ", ".join(f"{k}: {t}" for k, (t, _) in d.items()) + "}", {k: v for k, (_, v) in d.items()})
        ),
    )


@settings(max_examples=examples(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(KEY, node(), min_size=1, max_size=6))
def test_generated_yaml_1_2_documents_round_trip(doc):
    text = "".join(f"{k}: {t}\n" for k, (t, _) in doc.items())
    assert load(text) == {k: v for k, (_, v) in doc.items()}


@settings(max_examples=examples(100), deadline=None)
@given(number())
def test_numbers_load_as_numbers_in_a_study_field(pair):
    text, value = pair
    assert load(f"horizon: {text}")["horizon"] == value
    try:
        s = parse(Study, load(f"horizon: {text}\ncontrol_dt: 0.001"), source="f")
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("f: horizon: ")
    else:
        assert s.horizon == float(value)


PIECES = st.sampled_from(
    list("[]{}:,-?&*!|>'\"#%@`~.0123456789eE+abnxy\\ \t\n")
    + [
        "\n  ",
        "\n    ",
        ": ",
        "- ",
        "&a ",
        "*a",
        "!!",
        "!!int ",
        "<<: ",
        "---\n",
        "\\u",
        "\\uDC80",
        "horizon",
        "plant",
        "1e-3",
        ".inf",
    ]
)


@settings(max_examples=examples(500), deadline=None)
@given(st.lists(PIECES, max_size=40).map("".join))
def test_every_generated_text_loads_or_is_refused_in_one_line(text):
    try:
        doc = load(text)
        if isinstance(doc, dict):
            parse(Study, doc, source="f")
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("f: ")


@settings(max_examples=examples(300), deadline=None)
@given(st.text(st.one_of(st.characters(), st.characters(min_codepoint=0xD800, max_codepoint=0xDFFF)), max_size=30))
def test_every_set_text_splits_or_is_refused_in_one_line(text):
    try:
        field, value = split_override(text)
    except ConfigError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("set: ")
    else:
        assert field and "=" in text
        apply_overrides({}, [(field, value)], source="f")  # the pair is data that apply_overrides takes
