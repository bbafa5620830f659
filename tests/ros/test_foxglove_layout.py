"""docs/foxglove_layout.json: a Foxglove layout whose panels name only recorded topics, and
whose message paths name fields those topics' messages have.

The recorded topics are the stack's topic table (`interface.FIXED_TOPICS` and the bodies'
/optitrack/<body>/pose): the recorder under bringup subscribes to all of it up front.
"""

from __future__ import annotations

import importlib
import json
import re
from pathlib import Path

import pytest

from tamp_planner.ros import interface

REPO = Path(__file__).resolve().parents[2]
LAYOUT = REPO / "docs" / "foxglove_layout.json"
BODY_TOPIC = re.compile(r"^/optitrack/[^/]+/pose$")
#: topic -> message type of what a run's MCAP holds (bodies: /optitrack/<body>/pose): the
#: stack's topic table, to which the recorder subscribes up front (tests/ros/test_recording.py)
RECORDED = {t.name: t.type_name.replace("/msg/", "/") for t in interface.FIXED_TOPICS}
#: /tamp/status keys the layout reads, and the planner node's code that sets them
STATUS_KEYS = ("decision_time_s", "chosen_speed")
NODE = REPO / "tamp_planner" / "tamp_planner" / "ros" / "planner_node.py"


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text())


def _panels(node: object) -> list[str]:
    """Panel ids in a layout tree (a panel id, or a split with first and second)."""
    if isinstance(node, str):
        return [node]
    assert isinstance(node, dict), node
    return _panels(node["first"]) + _panels(node["second"])


def _paths(config: dict) -> list[str]:
    """Every topic or message path a panel config names."""
    out = [p["value"] for p in config.get("paths", [])]
    out += [config["topicPath"]] if "topicPath" in config else []
    return out + list(config.get("topics", {}))


def _topic(path: str) -> str:
    return re.match(r"^/[A-Za-z0-9_/]+", path).group(0).rstrip("/")


def test_it_is_a_layout_whose_tree_and_panels_agree(layout) -> None:
    assert {"configById", "layout", "globalVariables"} <= set(layout)
    assert sorted(_panels(layout["layout"])) == sorted(layout["configById"])
    kinds = {pid.split("!")[0] for pid in layout["configById"]}
    assert {"3D", "Plot", "RawMessages", "Table"} <= kinds


def test_every_topic_it_names_is_recorded(layout) -> None:
    for name in ("TOOL_POSE", "JOINT_STATES", "CMD_VEL", "GRIPPER_CMD", "PLAN", "STATUS",
                 "CLOCK"):
        assert getattr(interface, name) in RECORDED, name
    assert BODY_TOPIC.match(interface.body_topic("object"))
    named = {_topic(p) for c in layout["configById"].values() for p in _paths(c)}
    assert named and all(t in RECORDED or BODY_TOPIC.match(t) for t in named), named


def test_the_3d_panel_follows_the_table_and_shows_scene_and_plan(layout) -> None:
    (three_d,) = [c for pid, c in layout["configById"].items() if pid.startswith("3D!")]
    assert three_d["followTf"] == "table"
    for topic in ("/tamp/scene", "/tamp/plan"):
        assert three_d["topics"][topic]["visible"] is True


def _message_class(type_name: str) -> type:
    pkg, name = type_name.split("/")[0], type_name.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def _resolve(type_name: str, fields: list[str]) -> str:
    """The type of a field path (names, each maybe indexed or filtered) in a message."""
    for field in fields:
        name = re.sub(r"[\[{].*$", "", field)
        types = _message_class(type_name).get_fields_and_field_types()
        assert name in types, (type_name, name)
        type_name = re.sub(r"^sequence<(.*?)(, \d+)?>$", r"\1", types[name])
        type_name = re.sub(r"\[\d*\]$", "", type_name)
    return type_name


def test_every_message_path_names_fields_of_its_topic(layout) -> None:
    plotted = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    assert "/tamp/cmd_vel.twist.linear.x" in plotted
    for path in plotted + [c["topicPath"] for c in layout["configById"].values()
                           if "topicPath" in c]:
        topic = _topic(path)
        fields = [f for f in re.split(r"\.(?![^{]*})", path[len(topic):]) if f]
        leaf = _resolve(RECORDED[topic], fields)
        if path in plotted:
            assert leaf in ("double", "float", "string"), (path, leaf)  # strings: numbers
    node = NODE.read_text()
    for key in STATUS_KEYS:
        assert any(f'key=="{key}"' in p for p in plotted), key
        assert f"{key}=" in node, key  # the node still sets it on /tamp/status
