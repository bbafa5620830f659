"""Scenes: generators follow Sec. 8.1, YAML round-trips, bad files name the bad field."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from tamp_planner import scenarios
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import SceneError, load_scene, scene_from_dict


@pytest.mark.parametrize("task", ["push-low", "push-high"])
def test_generated_objects_follow_the_footnote_ranges(task: str) -> None:
    shapes = set()
    for seed in range(40):
        scene = make_scene(task, seed)
        (obj,) = scene.objects
        shapes.add(obj.shape)
        assert obj.target
        assert scenarios.MASS[0] <= obj.mass <= scenarios.MASS[1]
        assert scenarios.FRICTION[0] <= obj.friction <= scenarios.FRICTION[1]
        if obj.shape == "box":
            assert all(scenarios.BOX_XY[0] <= s <= scenarios.BOX_XY[1] for s in obj.size[:2])
            assert scenarios.BOX_Z[0] <= obj.size[2] <= scenarios.BOX_Z[1]
        else:
            assert scenarios.CYL_R[0] <= obj.size[0] <= scenarios.CYL_R[1]
            assert scenarios.CYL_Z[0] <= obj.size[1] <= scenarios.CYL_Z[1]
        # around 0.1 m from the lower edge of the 0.6 m table, on its centre axis
        assert abs(obj.pose[1] - (-0.2)) < 0.05 and abs(obj.pose[0]) < 0.05
        # the gripper starts behind the object, not inside it
        assert scene.gripper.pose[1] < obj.pose[1] - scene.gripper.reach
    assert shapes == {"box", "cylinder"}


def test_high_accuracy_is_narrow_with_a_small_goal() -> None:
    high, low = make_scene("push-high", 0), make_scene("push-low", 0)
    width = lambda s: s.table.bounds()[1] - s.table.bounds()[0]  # noqa: E731
    assert width(high) < width(low)
    assert high.goal.radius < low.goal.radius
    assert high.table.bounds()[3] - high.table.bounds()[2] == pytest.approx(0.6)


def test_same_seed_same_scene_and_yaml_round_trip(tmp_path) -> None:
    a, b = make_scene("push-high", 7), make_scene("push-high", 7)
    assert a == b
    assert make_scene("push-high", 8) != a
    path = tmp_path / "s.yaml"
    path.write_text(a.to_yaml())
    back = load_scene(path)
    assert back.objects[0].shape == a.objects[0].shape
    np.testing.assert_allclose(back.objects[0].pose, a.objects[0].pose, atol=1e-6)
    assert back.goal == a.goal


def _good() -> dict:
    return yaml.safe_load(make_scene("push-low", 0).to_yaml())


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["objects"][0].update(mass=-1.0), "objects[0].mass"),
        (lambda d: d["objects"][0].update(shape="sphere"), "objects[0].shape"),
        (lambda d: d["objects"][0].update(size=[0.1]), "objects[0].size"),
        (lambda d: d["objects"][0].update(pose=[5.0, 0.0, 0.0]), "objects[0].pose"),
        (lambda d: d["objects"][0].update(friction=float("nan")), "objects[0].friction"),
        (lambda d: d["objects"][0].update(target=False), "objects"),
        (lambda d: d["goal"].pop("radius"), "goal.radius"),
        (lambda d: d["table"]["rects"][0].update(size=[0.5, "wide"]), "table.rects[0].size[1]"),
        (lambda d: d.update(task="juggle"), "task"),
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d["gripper"].update(opening=0.5), "gripper.opening"),
    ],
)
def test_bad_scene_names_the_field(edit, field: str) -> None:
    d = _good()
    edit(d)
    with pytest.raises(SceneError) as err:
        scene_from_dict(d)
    assert err.value.field == field
    assert str(err.value).startswith(field)


def test_malformed_yaml_file_gives_a_scene_error(tmp_path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("task: push\nobjects: [\n")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(path)
    path.write_text("")
    with pytest.raises(SceneError, match="empty"):
        load_scene(path)


@pytest.mark.parametrize(("content", "message"), [
    (bytes(range(128, 256)), "not UTF-8 text (byte 0x80 at line 1)"),
    (b"task: push\nmeta: " + b"[" * 2000 + b"]" * 2000, "nested too deeply: more than 32 "
     "levels at line 2 column 38"),
    (b"name: a\n  task:push\n", "not valid YAML: line 2 column 3: 'task:push' continues the "
     "value above it"),
    (b"task: push\ntable: [\n", "not valid YAML: line 3 column 1: while parsing a flow "
     "node, expected the node content, but found '<stream end>'"),
    (b"task: push\n\tgoal: 1\n", "not valid YAML: line 2 column 1: while scanning for the "
     "next token, found character '\\t' that cannot start any token"),
    (b"- task: push\n", "must be a mapping of scene fields"),
    (b"objects: *nowhere\n", "not valid YAML: line 1 column 10: found undefined alias"),
    (b"a: &x [1, *x]\n", "not valid YAML: line 1 column 11: alias *x is inside the value"),
    (b"seed: !!int ten\n", "not valid YAML: line 1 column 7: cannot make a int of 'ten'"),
])
def test_a_file_that_is_no_scene_says_why_in_one_line(tmp_path, content: bytes,
                                                      message: str) -> None:
    """The reported bugs: random bytes (was a UnicodeDecodeError), deep nesting (a
    RecursionError), a typo that YAML folds into the value above ("task: is missing")."""
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(SceneError) as err:
        load_scene(path)
    assert str(err.value).startswith(message) and "\n" not in str(err.value), str(err.value)
    assert err.value.field == ""
