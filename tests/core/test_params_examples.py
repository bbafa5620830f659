"""The nodes' example parameter files and the parameter-file reader, without ROS.

Every parameter a node's scheme declares (its `param` fields and the planner settings it
takes, derived from the dataclasses) is in its example; the committed examples are the
generator's output; their values are the defaults; the reader types values and orders
sections as rcl does (the rclpy side of that is tests/ros/test_params_files.py).
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import pytest

from tamp_planner.config import PlannerConfig, flat_settings
from tamp_planner.ros import params as rp
from tamp_planner.ros.params_example import (
    NODES,
    declared_names,
    example_path,
    example_yaml,
    main,
    param_fields,
    setting_names,
    setting_notes,
    stale_examples,
)
from tamp_planner.ros.params_file import (
    ParamsFile,
    ParamsFileError,
    node_matches,
    parse_params_text,
    rcl_scalar,
    read_params_file,
)

ROOT = Path(__file__).resolve().parents[2]
#: a setting, commented out: `    # name: value`
COMMENTED = re.compile(r"^(\s+)# ([A-Za-z_][\w.]*): (\S+)$", re.M)
IDS = [s.stem for s in NODES]


def _example(scheme) -> tuple[dict[str, object], list[str]]:
    """(the values set in a node's committed example, the names commented out)."""
    path = example_path(ROOT, scheme)
    commented = [m[1] for m in COMMENTED.findall(path.read_text())]
    return read_params_file(path).values_for(scheme.node_name), commented


@pytest.mark.parametrize("scheme", NODES, ids=IDS)
def test_every_declared_parameter_is_in_its_example(scheme) -> None:
    values, commented = _example(scheme)
    fields = [f.name for f in param_fields(scheme.schema)]
    assert list(values) == fields  # each field set, in the scheme's order
    assert commented == setting_names(scheme.schema)  # each planner setting, commented out
    assert set(declared_names(scheme.schema)) == set(values) | set(commented)
    every = list(flat_settings(PlannerConfig()))
    physics = [k for k in every if k.startswith("physics.")]
    expected = {"tamp_planner": every, "tamp_sim_bridge": physics, "tamp_ur5_driver": []}
    assert commented == expected[scheme.package]  # all of them; the physics.*; none
    for f in param_fields(scheme.schema):
        assert f.metadata["doc"], f"{scheme.schema_name}.{f.name} has no doc"
        assert not f.metadata["required"] or f.metadata["example"] is not None, f.name


def test_every_planner_setting_has_its_note_in_the_planner_nodes_example() -> None:
    notes = setting_notes()
    assert set(notes) == set(flat_settings(PlannerConfig()))
    assert all(notes.values())
    assert notes["n_max"] == notes["n_min"] and "Physics step h" in notes["physics.timestep"]
    text = example_path(ROOT, NODES[0]).read_text()
    one_line = " ".join(line.strip(" #") for line in text.splitlines())
    assert "Physics step h (s). chosen: the largest step" in one_line
    assert "(default 0.005; clutter task: 0.01)" in one_line
    assert "# physics.noise_reach: 0.0" in text and "standing for None" in text


def test_the_committed_examples_are_the_generators_output(tmp_path: Path, capsys) -> None:
    assert stale_examples(ROOT) == [], "run python -m tamp_planner.ros.params_example"
    assert main(["--check"]) == 0
    for scheme in NODES:  # a copy of the source tree's packages, one example changed
        (tmp_path / scheme.package).mkdir()
        shutil.copy(ROOT / scheme.package / "setup.py", tmp_path / scheme.package)
        example_path(tmp_path, scheme).parent.mkdir()
        example_path(tmp_path, scheme).write_text(example_yaml(scheme))
    stale = example_path(tmp_path, NODES[1])
    stale.write_text(stale.read_text().replace("seed: 0", "seed: 1"))
    assert main(["--check", "--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tamp_sim_bridge/config/sim_bridge.params.yaml differs" in err[0]
    assert main(["--root", str(tmp_path)]) == 0
    assert stale.read_text() == example_yaml(NODES[1])
    assert main(["--check", "--root", str(tmp_path)]) == 0
    assert main(["--check", "--root", str(tmp_path / "nowhere")]) == 2


@pytest.mark.parametrize("scheme", NODES, ids=IDS)
def test_the_examples_values_are_the_defaults(scheme) -> None:
    """Every value of an example, the settings uncommented too, read as rcl types it, gives
    the scheme's default (a REQUIRED one its example; a setting the node's own default
    where it has one, `params.node_defaults`)."""
    text = COMMENTED.sub(r"\1\2: \3", example_path(ROOT, scheme).read_text())
    raw = parse_params_text(text).values_for(scheme.node_name)
    parsed = rp.parse_params(scheme.schema, raw)
    for f in param_fields(scheme.schema):
        expected = f.metadata["example"] if f.metadata["required"] else f.default
        assert getattr(parsed, f.name) == expected, f.name
    defaults = {**flat_settings(PlannerConfig()), **rp.node_defaults(scheme.schema)}
    got = getattr(parsed, "settings", None) or getattr(parsed, "physics", {})
    assert got == {k: defaults[k] for k in setting_names(scheme.schema)}


def test_no_package_folder_shadows_a_module() -> None:
    """A folder beside a package's code named like one of its modules (tamp_planner/config
    beside tamp_planner.config) is taken for that module, as a namespace package, by any
    Python started in the repository's root."""
    for setup in ROOT.glob("tamp_*/setup.py"):
        folder = setup.parent
        code = folder / folder.name
        for entry in folder.iterdir():
            if entry.is_dir() and entry != code:
                assert not (code / f"{entry.name}.py").exists(), entry
                assert not (code / entry.name).is_dir(), entry


# --- the reader ------------------------------------------------------------------------------
#: values measured with rclpy (a node declared from a params file): what rcl makes of them
RCL_TYPED = {"1e3": 1000.0, "08": 8.0, "017": 15, "0x10": 16, "+5": 5, "-0": 0, "y": True,
             "N": False, "Yes": True, "off": False, "null": "null", "~": "~", "1_000": "1_000",
             "0o17": "0o17", "2020-01-01": "2020-01-01", "1:30": "1:30", ".5": 0.5, "5.": 5.0,
             "1e": "1e", "0x1p3": 8.0, ".inf": math.inf, "9223372036854775808": 2.0 ** 63,
             "medium": "medium", "192.0.2.10": "192.0.2.10"}


def test_values_are_typed_as_rcl_types_them() -> None:
    for text, expected in RCL_TYPED.items():
        got = rcl_scalar(text)
        assert got == expected and type(got) is type(expected), (text, got)
    assert math.isnan(rcl_scalar("nan")) and rcl_scalar("5", quoted=True) == "5"
    text = ('n:\n  ros__parameters:\n    a: "1.0"\n    b: !!str 5\n    c: [1, 2]\n'
            '    w:\n      x: 1\n    w.y: 2\n    d: 1\n    d: 2\n')
    assert parse_params_text(text).values_for("n") == {"a": "1.0", "b": "5", "c": [1, 2],
                                                      "w.x": 1, "w.y": 2, "d": 2}


def test_sections_apply_in_the_order_they_first_appear() -> None:
    """rcl's rule (measured with rclpy): not the node's own section over /**, but the
    section that first appears later; a later value of a known section keeps its place."""
    def value(text: str, *extra: tuple[str, dict]) -> object:
        given = parse_params_text(text)
        for pattern, values in extra:
            given.add(pattern, values)
        return given.values_for("demo").get("k")

    def two(a: str, b: str) -> str:
        return f'"{a}":\n  ros__parameters:\n    k: 1\n"{b}":\n  ros__parameters:\n    k: 2\n'

    assert value(two("/**", "demo")) == 2 and value(two("demo", "/**")) == 2
    assert value(two("/**", "demo"), ("/**", {"k": 5})) == 2  # -p k:=5 after: /** is first
    assert value(two("demo", "/**"), ("/**", {"k": 5})) == 5
    assert value(two("demo", "/**"), ("demo", {"k": 5})) == 2  # -p demo:k:=5: demo is first
    assert value(two("/*", "/**/demo"), ("/**", {"k": 5}), ("demo", {"k": 6})) == 6
    assert value(two("other", "ns/demo")) is None  # another node, a namespaced one
    assert [node_matches(p, "/demo") for p in ("/**", "**", "*", "/*", "/**/demo", "demo",
                                               "/ns/*", "/**/other")] == [True] * 6 + [False] * 2
    nested = "ns:\n  demo:\n    ros__parameters:\n      k: 3\n"
    assert parse_params_text(nested).sections == {"/ns/demo": {"k": 3}}
    assert ParamsFile("f").values_for("demo") == {}


@pytest.mark.parametrize("content, problem", [
    (b"n: [\n", "not valid YAML"),
    (b"\xd7\x00", "not UTF-8 text"),
    (b"- 1\n", "must be a mapping of node names"),
    (b"n:\n  ros__parameters:\n    k:\n", "'k' has no value"),
    (b"n:\n  ros__parameters:\n    k: [1, 2.5]\n", "'k' mixes types"),
    (b"n:\n  ros__parameters:\n    k: [[1]]\n", "not of lists"),
    (b"n:\n  ros__parameters:\n", "ros__parameters must be a mapping"),
    (b"n: 5\n", "must hold ros__parameters"),
    (b"ros__parameters:\n  k: 1\n", "must be under a node's name"),
    (b"a: &x\n  ros__parameters:\n    k: 1\nb: *x\n", "an alias"),
    (b"n-1:\n  ros__parameters:\n    k: 1\n", "is not a node name"),
])
def test_a_bad_file_is_one_line_naming_the_file(tmp_path: Path, content: bytes,
                                                problem: str) -> None:
    path = tmp_path / "p.yaml"
    path.write_bytes(content)
    with pytest.raises(ParamsFileError) as err:
        read_params_file(path)
    text = str(err.value)
    assert text.startswith(f"{path}: ") and problem in text and "\n" not in text, text
    with pytest.raises(ParamsFileError, match="cannot read"):
        read_params_file(tmp_path / "missing.yaml")
