"""Bad input, fuzzed: the scene and calibration loaders, `tamp`'s flags and bringup's.

Every input either works or is refused with one line naming the problem (a SceneError or
CalibrationError; exit 2 with one line on stderr from a command line), never a traceback.
Hypothesis draws the cases (random seeds: a failure prints the case that reproduces it);
each test prints how many it tried (`pytest -s tests/ros/test_fuzz_inputs.py`). Then the three
reported bugs (random bytes, deep nesting, a YAML typo) through the real command lines.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import io
import math
import re
import subprocess
import sys
import warnings
from collections import Counter
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rostools import ros_env
from tamp_bringup import bringup
from tamp_planner import cli
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import Scene, SceneError, load_scene, scene_from_dict
from tamp_ur5_driver.calibration import (
    Calibration,
    CalibrationError,
    load_calibration,
    parse_calibration,
)

ROOT = Path(__file__).resolve().parents[2]

EXAMPLE_CALIBRATION = ROOT / "tamp_ur5_driver" / "config" / "calibration.example.yaml"
BIN = Path(sys.executable).parent


def fuzz(n: int) -> settings:
    """Hypothesis settings of one target: n cases, no deadline (a loaded machine), no
    example database in the work tree."""
    return settings(max_examples=n, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


@contextlib.contextmanager
def counted(target: str) -> Iterator[Counter]:
    """Count the cases a target tried, by outcome; print the counts at the end."""
    count: Counter = Counter()
    yield count
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted(count.items()) if k != "cases")
    print(f"\nfuzz {target}: {count['cases']} cases ({outcomes}), none a traceback")


def one_line(message: str) -> None:
    """A refusal's message: one short, non-empty line."""
    assert message and "\n" not in message and "\r" not in message, repr(message)
    assert len(message) < 400, message


@contextlib.contextmanager
def warnings_are_errors() -> Iterator[None]:
    """A warning would be a second line on stderr: treat it as a failure."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# --- strategies -------------------------------------------------------------------------------
BAD_NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, 1e-300, 10**400, -10**400,
               2**63, -1, -1.0, 0, 0.0, -0.0, 1e4, -1e4]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(),
                    st.sampled_from(BAD_NUMBERS), st.text(max_size=12),
                    st.binary(max_size=8))
#: words that make YAML: indicators, tags, anchors, scalars of every kind, a scene's keys
YAML_WORDS = ["[", "]", "{", "}", ":", ": ", " ", "  ", "\n", "\n  ", "- ", "-", ",", "?", "|",
              ">", "#", "'", '"', "\t", "&a ", "*a", "&b ", "*b", "!!int ", "!!float ",
              "!!str ", "!!binary ", "!!timestamp ", "!!set ", "!!map ", "!!seq ", "!!omap ",
              "!!python/object ", "!foo ", "<<: ", "%YAML 1.1\n", "---\n", "...\n", "~", "null",
              "true", "no", ".inf", "-.inf", ".nan", "0x1F", "0o17", "1_000", "1e400", "1.5",
              "-3", "2020-13-45", "2001-12-14t21:59:43.10-05:00", "\\", "\x00", "\x85",
              "\ufeff", "\u2028", "é", "task", "push", "clutter", "table", "rects", "center",
              "size", "objects", "gripper", "pose", "goal", "radius", "mass", "friction",
              "name", "meta", "tool", "limits", "workspace", "x", "y", "height"]
YAMLISH_TEXT = st.lists(st.sampled_from(YAML_WORDS), max_size=60).map("".join)
KEYS = st.one_of(st.text(max_size=10), st.sampled_from(YAML_WORDS[-23:]), st.integers(),
                 st.booleans(), st.none())
STRUCTURES = st.recursive(SCALARS, lambda kids: st.lists(kids, max_size=4)
                          | st.dictionaries(KEYS, kids, max_size=4), max_leaves=25)
REPLACEMENTS = st.one_of(st.sampled_from(BAD_NUMBERS), SCALARS, STRUCTURES)


def _paths(x: Any, prefix: tuple = ()) -> Iterator[tuple]:
    """Every path (keys and indices) into a plain YAML value, the root included."""
    yield prefix
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for key, value in items:
        yield from _paths(value, (*prefix, key))


def _mutate(doc: Any, data: st.DataObject) -> Any:
    """1-4 edits of doc: a field deleted, renamed, retyped, or set to NaN, inf, a huge, a
    negative or a random value; a list item duplicated."""
    doc = copy.deepcopy(doc)
    for _ in range(data.draw(st.integers(1, 4))):
        path = data.draw(st.sampled_from(list(_paths(doc))))
        op = data.draw(st.sampled_from(["delete", "set", "rename", "duplicate", "scale"]))
        if not path:
            doc = data.draw(REPLACEMENTS) if op == "set" else doc
            continue
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        if op == "delete":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            parent[data.draw(KEYS)] = parent.pop(key)
        elif op == "duplicate" and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif op == "scale" and isinstance(parent[key], float):
            parent[key] *= data.draw(st.sampled_from([-1, 0, 1e3, 1e300, -1e-9]))
        else:
            parent[key] = data.draw(REPLACEMENTS)
    return doc


def _dump(doc: Any) -> str | None:
    """doc as YAML text (NaN and inf as .nan and .inf), or None where YAML cannot hold it."""
    try:
        return yaml.safe_dump(doc, sort_keys=False)
    except yaml.YAMLError:
        return None


# --- (1) the scene loader ---------------------------------------------------------------------
GOOD_SCENE = yaml.safe_load(make_scene("push-high", 1).to_yaml())


def _scene_file(path: Path, content: bytes) -> str:
    """load_scene on content: a Scene, or a SceneError with one line; which one."""
    path.write_bytes(content)
    with warnings_are_errors():
        try:
            assert isinstance(load_scene(path), Scene)
        except SceneError as exc:
            one_line(str(exc))
            return "refused"
    return "loaded"


def _scene_dict(doc: Any) -> str:
    """scene_from_dict on doc: a Scene, or a SceneError with one line; which one."""
    with warnings_are_errors():
        try:
            assert isinstance(scene_from_dict(doc), Scene)
        except SceneError as exc:
            one_line(str(exc))
            return "refused"
    return "loaded"


def test_scene_loader_refuses_random_bytes_and_text_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "scene.yaml"
    with counted("scene loader: random bytes") as n:
        @fuzz(400)
        @given(st.binary(max_size=600))
        def case(content: bytes) -> None:
            n["cases"] += 1
            n[_scene_file(path, content)] += 1
        case()
    with counted("scene loader: random text and YAML-ish text") as n:
        @fuzz(800)
        @given(st.one_of(st.text(max_size=300), YAMLISH_TEXT))
        def case(text: str) -> None:
            n["cases"] += 1
            n[_scene_file(path, text.encode("utf-8", "surrogatepass"))] += 1
        case()


def test_scene_loader_on_random_structures_and_deep_nesting(tmp_path: Path) -> None:
    path = tmp_path / "scene.yaml"
    with counted("scene loader: random YAML structures (dict and file)") as n:
        @fuzz(500)
        @given(STRUCTURES)
        def case(doc: Any) -> None:
            n["cases"] += 1
            n["dict " + _scene_dict(doc)] += 1
            text = _dump(doc)
            if text is not None:
                n["file " + _scene_file(path, text.encode())] += 1
        case()
    with counted("scene loader: nesting 1-3000 deep, flow and block") as n:
        @fuzz(60)
        @given(st.integers(1, 3000), st.sampled_from(["[", "{a: ", "- ", "a:\n"]))
        def case(depth: int, opener: str) -> None:
            n["cases"] += 1
            if opener == "a:\n":
                depth = min(depth, 400)  # indentation grows with depth: 400 is 80 KB
            if opener == "- ":
                text = "- " * depth + "x"
            elif opener == "a:\n":
                text = "".join(" " * i + "a:\n" for i in range(depth)) + " " * depth + "x"
            else:
                text = opener * depth + "x" + ("]" if opener == "[" else "}") * depth
            content = (f"task: push\nmeta: {{deep: {text}}}\n".encode()
                       if opener in "[{" else text.encode())
            n[_scene_file(path, content)] += 1
        case()


def test_scene_loader_on_mutated_valid_scenes(tmp_path: Path) -> None:
    path = tmp_path / "scene.yaml"
    with counted("scene loader: mutations of push-high seed 1 (dict and file)") as n:
        @fuzz(1000)
        @given(st.data())
        def case(data: st.DataObject) -> None:
            n["cases"] += 1
            doc = _mutate(GOOD_SCENE, data)
            n["dict " + _scene_dict(doc)] += 1
            text = _dump(doc)
            if text is not None:
                n["file " + _scene_file(path, text.encode())] += 1
        case()


def test_scene_file_problems_are_one_line(tmp_path: Path) -> None:
    cases = {"a directory": tmp_path, "missing": tmp_path / "nope.yaml",
             "a dangling link": tmp_path / "link.yaml", "empty": tmp_path / "empty.yaml",
             "comments only": tmp_path / "comments.yaml", "a list": tmp_path / "list.yaml",
             "a string": tmp_path / "str.yaml", "null": tmp_path / "null.yaml",
             "too large": tmp_path / "large.yaml", "two documents": tmp_path / "two.yaml"}
    (tmp_path / "link.yaml").symlink_to(tmp_path / "gone")
    (tmp_path / "empty.yaml").write_text("")
    (tmp_path / "comments.yaml").write_text("# task: push\n\n")
    (tmp_path / "list.yaml").write_text("- task: push\n")
    (tmp_path / "str.yaml").write_text("task push\n")
    (tmp_path / "null.yaml").write_text("~\n")
    (tmp_path / "large.yaml").write_text("# " + "x" * (2 << 20))
    (tmp_path / "two.yaml").write_text("task: push\n---\ntask: clutter\n")
    expect = {"a directory": "cannot read: Is a directory", "missing": "cannot read: No such",
              "a dangling link": "cannot read: No such", "empty": "is empty",
              "comments only": "is empty", "a list": "must be a mapping", "a string":
              "must be a mapping", "null": "must be a mapping", "too large": "larger than",
              "two documents": "single document"}
    for what, path in cases.items():
        with pytest.raises(SceneError) as err:
            load_scene(path)
        one_line(str(err.value))
        assert expect[what] in str(err.value), (what, str(err.value))


# --- (2) the calibration loader ---------------------------------------------------------------
GOOD_CALIBRATION = yaml.safe_load(EXAMPLE_CALIBRATION.read_text())


def _calibration_file(path: Path, content: bytes) -> str:
    """load_calibration on content: loaded, or refused with one line."""
    path.write_bytes(content)
    with warnings_are_errors():
        try:
            assert isinstance(load_calibration(str(path)), Calibration)
        except CalibrationError as exc:
            one_line(str(exc))
            return "refused"
    return "loaded"


def _calibration_dict(doc: Any) -> str:
    """parse_calibration on doc: loaded, or refused with one line."""
    with warnings_are_errors():
        try:
            assert isinstance(parse_calibration(doc), Calibration)
        except CalibrationError as exc:
            one_line(str(exc))
            return "refused"
    return "loaded"


def test_calibration_loader_refuses_bad_files_with_one_line(tmp_path: Path) -> None:
    path = tmp_path / "calibration.yaml"
    with counted("calibration loader: random bytes, text and YAML-ish text") as n:
        @fuzz(800)
        @given(st.one_of(st.binary(max_size=600), st.text(max_size=300).map(str.encode),
                         YAMLISH_TEXT.map(lambda t: t.encode("utf-8", "surrogatepass"))))
        def case(content: bytes) -> None:
            n["cases"] += 1
            n[_calibration_file(path, content)] += 1
        case()
    with counted("calibration loader: random YAML structures (dict and file)") as n:
        @fuzz(500)
        @given(STRUCTURES)
        def case(doc: Any) -> None:
            n["cases"] += 1
            n["dict " + _calibration_dict(doc)] += 1
            text = _dump(doc)
            if text is not None:
                n["file " + _calibration_file(path, text.encode())] += 1
        case()
    for bad in (b"\xd7\x00\xff", b"a: " + b"[" * 3000, b"tool:\n  height: 0.03\n height: 1\n"):
        path.write_bytes(bad)
        with pytest.raises(CalibrationError) as err:
            load_calibration(str(path))
        one_line(str(err.value))
    with pytest.raises(CalibrationError, match="cannot read: Is a directory"):
        load_calibration(str(tmp_path))


def test_calibration_loader_on_mutated_example(tmp_path: Path) -> None:
    path = tmp_path / "calibration.yaml"
    with counted("calibration loader: mutations of calibration.example.yaml") as n:
        @fuzz(1000)
        @given(st.data())
        def case(data: st.DataObject) -> None:
            n["cases"] += 1
            doc = _mutate(GOOD_CALIBRATION, data)
            n["dict " + _calibration_dict(doc)] += 1
            text = _dump(doc)
            if text is not None:
                n["file " + _calibration_file(path, text.encode())] += 1
        case()


# --- (3) the flags of `tamp` ------------------------------------------------------------------
def _tamp_flags() -> dict[str, list[argparse.Action]]:
    """The real flags (and positionals) of each `tamp` command, from its parser."""
    parser = cli._parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {name: [a for a in p._actions if not isinstance(a, argparse._HelpAction)]
            for name, p in sub.choices.items()}


#: the commands fuzzed here: each stops at validation given its poison (below), so no case
#: does real work. A new command joins once its cases are known to be cheap.
FUZZED = ("scene", "episode", "sweep", "plot", "bench", "calibrate")
TAMP_FLAGS = {k: v for k, v in _tamp_flags().items() if k in FUZZED}
#: text as a command line can give it (argv holds no NUL and, as str, no lone surrogate)
ARG_TEXT = st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)
NUMBERS = st.one_of(st.integers(-10**6, 10**6).map(str), st.floats().map(repr),
                    st.sampled_from(["nan", "inf", "-inf", "1e999", "0", "-0", "1e-9", "0x10",
                                     "1_0", " 3", "", "3.5"]))
LISTS = st.sampled_from(["push-low,push-high", "tampc,mpc", "none,high", "medium,0.2", "bogus",
                         ",", "medium,", "clutter", "push-L,push-changing", "tree,lattice"])
LEVELS = st.sampled_from(["none", "low", "medium", "high", "0.1", "0", "-1", "nan", "inf",
                          "1e999", "B", ""])


def _paths_for(tmp: Path) -> st.SearchStrategy[str]:
    """Paths a flag may name: a missing file, a directory, a bad scene, an output."""
    return st.sampled_from([str(tmp / "missing.yaml"), str(tmp), str(tmp / "bad.yaml"),
                            str(tmp / "out"), "run.mp4", "run.avi", ""])


def _value(action: argparse.Action, data: st.DataObject, tmp: Path) -> list[str]:
    """The argument of one action: mostly one of the kind it wants, now and then any text."""
    if action.nargs == 0:
        return []
    if action.choices:
        good = st.sampled_from(sorted(map(str, action.choices)))
    elif action.type is int:
        good = st.integers(0, 40).map(str)
    elif action.type is float:
        good = st.one_of(st.floats(1e-3, 1e3).map(repr), st.sampled_from(["0", "-1", "nan"]))
    elif action.dest in ("tasks", "planners", "levels", "workloads"):
        good = LISTS
    elif action.dest == "uncertainty":
        good = LEVELS
    elif action.dest in ("scene", "out", "render", "video", "dir"):
        good = _paths_for(tmp)
    else:
        good = ARG_TEXT
    bad = st.one_of(NUMBERS, ARG_TEXT)
    return [data.draw(st.one_of(good, good, good, bad))]


def _poison(command: str, tmp: Path, data: st.DataObject) -> list[str]:
    """Last flags that make the run stop at validation, before any work: an episode, a
    sweep or a bench is never run here (a guard fails the case if one were)."""
    if command == "episode":
        return data.draw(st.sampled_from([["--time-limit", "0"], ["--time-limit", "-1"],
                                          ["--time-limit", "nan"], ["--video", "run.avi"],
                                          ["--scene", str(tmp / "missing.yaml")],
                                          ["--scene", str(tmp / "bad.yaml")],
                                          ["--scene", str(tmp)]]))
    if command == "sweep":
        return data.draw(st.sampled_from([["--scenes", "0"], ["--workers", "0"],
                                          ["--ray-cpus", "0"], ["--snapshots", "-1"]]))
    if command == "bench":
        return data.draw(st.sampled_from([["--repeats", "0"], ["--tries", "-3"]]))
    return []


def _tamp_argv(data: st.DataObject, tmp: Path) -> list[str]:
    """A command (or junk), its flags, each present or not, in any order, a junk argument
    now and then, and the poison."""
    command = data.draw(st.sampled_from([*TAMP_FLAGS, *TAMP_FLAGS, "bogus", ""]))
    actions = TAMP_FLAGS.get(command, [])
    chosen = [a for a in actions if data.draw(st.integers(0, 9)) < (8 if a.required else 3)]
    chosen = data.draw(st.permutations(chosen))
    argv = [command] if command else []
    for action in chosen:
        if action.option_strings:
            argv.append(data.draw(st.sampled_from(action.option_strings)))
        argv += _value(action, data, tmp)
        if data.draw(st.integers(0, 19)) == 0:
            argv.append(data.draw(st.one_of(ARG_TEXT, NUMBERS)))
    return argv + _poison(command, tmp, data)


def _run_tamp(argv: list[str]) -> tuple[int, str]:
    """cli.main in-process: its exit code and stderr; any other exception fails the case."""
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err), \
            warnings_are_errors():
        try:
            code = cli.main(argv)
        except SystemExit as exc:
            code = 0 if exc.code is None else exc.code
    return code, err.getvalue()


def _no_work(*_: object, **__: object) -> None:
    raise AssertionError("a fuzz case would have started real work")


def test_tamp_flags_give_0_or_one_line_and_exit_2(tmp_path: Path, monkeypatch) -> None:
    from tamp_planner import bench, study

    monkeypatch.chdir(tmp_path)  # a relative path names nothing real
    monkeypatch.setattr(cli, "run_episode", _no_work)
    monkeypatch.setattr(study, "run_jobs", _no_work)
    monkeypatch.setattr(bench, "run_bench", _no_work)
    left = sorted(set(_tamp_flags()) - set(FUZZED))
    if left:
        print(f"\ntamp commands not fuzzed (not in FUZZED): {', '.join(left)}")
    (tmp_path / "bad.yaml").write_bytes(b"\xd7" + b"[" * 100)
    with counted("tamp flags (cli.main in-process)") as n:
        @fuzz(1000)
        @given(st.data())
        def case(data: st.DataObject) -> None:
            n["cases"] += 1
            argv = _tamp_argv(data, tmp_path)
            code, err = _run_tamp(argv)
            n[f"exit {code}"] += 1
            if code == 0:
                return
            assert code == 2, (argv, code, err)
            one_line(err.strip())
            assert err.startswith("tamp: error: "), err
            parsing = ("tamp: error: argument ", "the following arguments are required",
                       "unrecognized arguments", "invalid choice")
            if not any(p in err for p in parsing):
                n["of which past argparse"] += 1
        case()


def test_tamp_negative_seed_is_one_line_and_exit_2() -> None:
    for argv in (["scene", "--scenario", "push-low", "--seed", "-1"],
                 ["episode", "--scenario", "push-low", "--seed", "-1", "--time-limit", "0"]):
        code, err = _run_tamp(argv)
        assert code == 2 and len(err.strip().splitlines()) == 1, (argv, err)


def test_an_argument_with_a_newline_is_still_one_line(capsys) -> None:
    code, err = _run_tamp(["scene", "--scenario", "push-low", "--seed", "1", "a\nb"])
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    with pytest.raises(SystemExit):
        bringup.parse_args(["a\nb"])
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


# --- (4) bringup's arguments ------------------------------------------------------------------
def _bringup_flags() -> dict[str, list[str] | None]:
    """bringup's real flags, read from its usage line: flag -> its choices ([] for any
    value, None for a flag that takes none)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        bringup.parse_args(["--help"])
    usage = out.getvalue().split("\n\n")[0]
    flags: dict[str, list[str] | None] = {}
    for flag, arg in re.findall(r"\[(--[a-z][a-z-]*)(?: ([^\]]+))?\]", usage):
        flags[flag] = (None if not arg else arg[1:-1].split(",") if arg.startswith("{")
                       else [])
    return flags


BRINGUP_FLAGS = _bringup_flags()
BRINGUP_VALUES = {
    "--scenario": st.sampled_from(["push-low", "push-high", "clutter", "push-L", "bogus"]),
    "--seed": st.integers(-3, 40).map(str), "--domain": st.integers(-2, 104).map(str),
    "--uncertainty": LEVELS, "--real-time-factor": NUMBERS, "--timeout": NUMBERS,
    "--param": st.sampled_from(["dt=0.5", "physics.timestep=0.01", "=", "dt=", "=1", "dt",
                                "n_max=3", "a=b=c"]),
    "--robot-ip": st.sampled_from(["127.0.0.1", "10.0.0.2", "", "robot"]),
    "--mocap-server": st.sampled_from(["127.0.0.1", "::1", ""]),
}


def _bringup_argv(data: st.DataObject) -> list[str]:
    """bringup's flags, each present or not, in any order, each with a value of its kind
    mostly, and a junk argument now and then."""
    argv: list[str] = []
    flags = data.draw(st.permutations(sorted(BRINGUP_FLAGS)))
    for flag in flags[:data.draw(st.integers(0, len(flags)))]:
        argv.append(flag)
        choices = BRINGUP_FLAGS[flag]
        if choices is not None:
            good = (st.sampled_from(choices) if choices
                    else BRINGUP_VALUES.get(flag, st.sampled_from(["x.yaml", "out.mcap", ""])))
            argv.append(data.draw(st.one_of(good, good, good, NUMBERS, ARG_TEXT)))
        if data.draw(st.integers(0, 19)) == 0:
            argv.append(data.draw(st.one_of(ARG_TEXT, NUMBERS)))
    return argv


def test_bringup_arguments_give_a_namespace_or_one_line_and_exit_2(capsys) -> None:
    assert {"--robot", "--domain", "--param", "--scene", "--timeout"} <= set(BRINGUP_FLAGS)
    with counted("bringup parse_args") as n:
        @fuzz(1000)
        @given(st.data())
        def case(data: st.DataObject) -> None:
            n["cases"] += 1
            argv = _bringup_argv(data)
            capsys.readouterr()
            try:
                with warnings_are_errors():
                    args = bringup.parse_args(argv)
            except SystemExit as exc:
                err = capsys.readouterr().err
                n[f"exit {exc.code}"] += 1
                if exc.code == 0:  # --help, abbreviated
                    assert any("--help".startswith(a) and a.startswith("--h") for a in argv)
                    return
                assert exc.code == 2, (argv, exc.code, err)
                one_line(err.strip())
                assert err.startswith("bringup: error: "), err
                return
            assert isinstance(args, argparse.Namespace)
            n["a Namespace"] += 1
        case()

# --- the reported bugs, through the real command lines ---------------------------------------
def _bad_files(tmp: Path) -> dict[str, Path]:
    files = {"random-bytes.yaml": bytes(range(256)) * 4,
             "deep.yaml": b"task: push\nmeta: " + b"[" * 5000 + b"]" * 5000 + b"\n",
             "typo.yaml": make_scene("push-low", 0).to_yaml().replace(
                 "task: push", "  task:push").encode()}
    for name, content in files.items():
        (tmp / name).write_bytes(content)
    return {name: tmp / name for name in files}


def _check_refused(proc: subprocess.Popen, what: str, needle: str) -> None:
    _, err = proc.communicate(timeout=90)
    lines = err.strip().splitlines()
    assert proc.returncode == 2, (what, proc.returncode, err)
    assert len(lines) == 1 and "Traceback" not in err and needle in lines[0], (what, err)


EXPECTED = {"random-bytes.yaml": "not UTF-8 text", "deep.yaml": "nested too deeply",
            "typo.yaml": "'task:push' continues the value above it"}


def test_bad_scene_and_calibration_files_are_one_line_and_exit_2(tmp_path: Path) -> None:
    """`tamp episode --scene`, the planner node and the UR5 driver, all at once."""
    files = _bad_files(tmp_path)
    good_scene = tmp_path / "good.yaml"
    good_scene.write_text(make_scene("push-low", 0).to_yaml())
    run: Callable[..., subprocess.Popen] = lambda cmd, **kw: subprocess.Popen(  # noqa: E731
        [str(c) for c in cmd], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        **kw)
    env = ros_env(95)
    started = []
    for name, path in files.items():
        started.append((run([BIN / "tamp", "episode", "--scenario", "push-low", "--scene", path]),
                         f"tamp episode --scene {name}", EXPECTED[name]))
        started.append((run([BIN / "tamp-planner-node", "--ros-args", "-p",
                             f"scene_file:={path}"], env=env),
                        f"tamp-planner-node scene_file:={name}", EXPECTED[name]))
    for name in ("random-bytes.yaml", "deep.yaml"):
        started.append((run([BIN / "tamp-ur5-driver", "--ros-args", "-p", "robot_ip:=127.0.0.1",
                             "-p", "mocap_server:=127.0.0.1", "-p", f"scene_file:={good_scene}",
                             "-p", f"calibration_file:={files[name]}"], env=env),
                        f"tamp-ur5-driver calibration_file:={name}", EXPECTED[name]))
    for proc, what, needle in started:
        _check_refused(proc, what, needle)
