"""Parameter files (`--ros-args --params-file FILE`, bringup's `--params-file`), over ROS.

- the ROS-free reader (`tamp_planner.ros.params_file`) gets what rclpy gets, for tricky
  values, section orders and bringup's own command line, a node declared from each in this
  process;
- each node starts from its example (`--params-file EXAMPLE` plus `-p` for the REQUIRED
  values that must name real files, or the protocol fakes): the planner publishes its
  waiting status, the bridge its tool pose, the driver its arm ready against the fakes;
- a bad value in a file: the node exits 2 with one line naming the parameter, and bringup
  exits 2 with one line naming the file and the parameter before it starts anything;
- a sim bringup takes a file end to end: a planner setting of it (dt) is in the recorded
  status, its /** section reaches both nodes, and bringup's own --seed wins over the
  file's, with a warning.

The ROS domains are named 40-49 here (rostools.ros_domain).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from fakes._net import HOST
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.node import Node
from test_ur5_driver import (  # noqa: F401  (fixtures: the fakes, the scene and its files)
    DIAGNOSTICS,
    DRIVER,
    cell,
    diagnostics,
    files,
    scene,
    wait_until,
)

from rostools import Starter, bringup_domain, ros_domain, ros_env
from tamp_bringup import bringup
from tamp_bringup.processes import node_commands
from tamp_planner.recording import Recording
from tamp_planner.ros.interface import LATCHED_QOS, RELIABLE_QOS, STATUS, TOOL_POSE
from tamp_planner.ros.params import ROS_BUILTIN_PARAMS
from tamp_planner.ros.params_example import NODES, example_path
from tamp_planner.ros.params_file import ParamsFile, rcl_value, read_params_file
from tamp_planner.ros.runner import given_params
from tamp_planner.scenarios import make_scene
from tamp_planner.topics import status_values

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
EXAMPLE = {s.package: example_path(ROOT, s) for s in NODES}


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _section(node: str, body: str) -> str:
    lines = "".join(f"    {line}\n" for line in body.strip().splitlines())
    return f"{node}:\n  ros__parameters:\n{lines}"


# --- the reader against rclpy ----------------------------------------------------------------
def _rclpy_params(ros_args: list[str], node: str) -> dict[str, object]:
    """The parameters rclpy gives a node named `node` started with these --ros-args."""
    context = Context()
    rclpy.init(args=["probe", "--ros-args", *ros_args], context=context,
               domain_id=ros_domain(40))
    try:
        made = Node(node, context=context, automatically_declare_parameters_from_overrides=True,
                    start_parameter_services=False, enable_rosout=False)
        try:  # a list parameter's value is an array.array
            return {k: v.tolist() if hasattr(v, "tolist") else v
                    for k, v in given_params(made).items()}
        finally:
            made.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def _modelled(ros_args: list[str], node: str) -> dict[str, object]:
    """What the reader says the node gets from the same --ros-args (files and -p in order:
    `-p NAME:=VALUE` is section /**, `-p NODE:NAME:=VALUE` the node's)."""
    model = ParamsFile("args")
    for flag, value in zip(ros_args[::2], ros_args[1::2], strict=True):
        if flag == "--params-file":
            for pattern, values in read_params_file(value).sections.items():
                model.add(pattern, values)
        else:
            rule, _, text = value.partition(":=")
            owner, _, name = rule.rpartition(":")
            model.add(owner or "/**", {name: rcl_value(text)})
    return model.values_for(node)


TYPED = """k_float_e: 1e3
k_octal: 017
k_hex: 0x10
k_float_zero: 08
k_yes: Yes
k_n: n
k_null: null
k_quoted: "1.0"
k_str_tag: !!str 5
k_date: 2020-01-01
k_list: [1, 2]
nested:
  x: 1.5
nested.y: text
"""


def _two(a: str, b: str) -> str:
    return _section(f'"{a}"', "k: 1") + _section(f'"{b}"', "k: 2")


def test_the_reader_gets_what_rclpy_gets(tmp_path: Path) -> None:
    typed = _write(tmp_path / "typed.yaml", _section("demo", TYPED))
    cases = [[typed], [_two("/**", "demo"), "k:=5"], [_two("demo", "/**"), "k:=5"],
             [_two("demo", "/**"), "demo:k:=5"], [_two("/*", "/**/demo"), "k:=5", "demo:k:=6"],
             ["k:=5", _two("demo", "/*"), "k:=6"], [_two("other", "/ns/demo"), "k:=[1,2]"]]
    for n, case in enumerate(cases):
        ros_args: list[str] = []
        for item in case:
            if isinstance(item, Path) or not item.startswith(("k:", "demo:")):
                path = item if isinstance(item, Path) else _write(tmp_path / f"{n}.yaml", item)
                ros_args += ["--params-file", str(path)]
            else:
                ros_args += ["-p", item]
        model, got = _modelled(ros_args, "demo"), _rclpy_params(ros_args, "demo")
        assert {k: got.get(k) for k in model} == model, (case, got)
        assert set(got) - set(model) <= ROS_BUILTIN_PARAMS, (case, got)


def test_bringups_own_values_win_wherever_the_file_puts_its_sections(tmp_path: Path) -> None:
    """bringup's command lines, run through rcl: its own values win over the planner's own
    section and over /**, before or after it; the file's other values reach the node."""
    scene_file = _write(tmp_path / "scene.yaml", make_scene("push-low", 0).to_yaml())
    layouts = {"/** first": _section("/**", "seed: 5\nuncertainty: low\nn_max: 4")
                            + _section("tamp_planner", "seed: 7\ndt: 0.25"),
               "/** last": _section("tamp_planner", "seed: 7\ndt: 0.25")
                           + _section("/**", "seed: 5\nuncertainty: low\nn_max: 4")}
    for name, text in layouts.items():
        args = bringup.parse_args(["--seed", "3", "--params-file",
                                   str(_write(tmp_path / "p.yaml", text))])
        ros_args = node_commands(args, scene_file)["tamp-planner-node"][2:]
        got, model = _rclpy_params(ros_args, "tamp_planner"), _modelled(ros_args, "tamp_planner")
        assert {k: got.get(k) for k in model} == model, (name, got)
        assert (got["seed"], got["uncertainty"], got["dt"], got["n_max"]) == (
            3, "medium", 0.25, 4), (name, got)


# --- each node starts from its example -------------------------------------------------------
def test_the_planner_and_the_bridge_start_from_their_examples(procs: Starter, probe_on,
                                                              tmp_path: Path) -> None:
    scene_file = _write(tmp_path / "scene.yaml", make_scene("push-low", 0).to_yaml())
    planner_probe, bridge_probe = probe_on(41), probe_on(42)
    planner_probe.listen(DiagnosticArray, STATUS, LATCHED_QOS)
    bridge_probe.listen(PoseStamped, TOOL_POSE)
    started = {
        "planner": procs([BIN / "tamp-planner-node", "--ros-args", "--params-file",
                          EXAMPLE["tamp_planner"], "-p", f"scene_file:={scene_file}"],
                         41, "planner"),
        "bridge": procs([BIN / "tamp-sim-bridge", "--ros-args", "--params-file",
                         EXAMPLE["tamp_sim_bridge"], "-p", f"scene_file:={scene_file}"],
                        42, "bridge")}
    bridge_probe.wait_for(TOOL_POSE)
    planner_probe.wait_for(STATUS)
    status = status_values(planner_probe.messages(STATUS)[0][1])
    assert status["state"] == "waiting" and float(status["dt"]) == 0.5, status
    assert float(status["command_rate_hz"]) == 50.0  # the example's value
    for name, proc in started.items():
        assert proc.poll() is None, (name, proc.log_path.read_text())
    assert "poses at 120.0 Hz" in started["bridge"].log_path.read_text()


def test_the_driver_starts_from_its_example(procs: Starter, probe_on, cell,  # noqa: F811
                                            files) -> None:  # noqa: F811 (the fixtures)
    probe = probe_on(43)
    probe.listen(DiagnosticArray, DIAGNOSTICS, RELIABLE_QOS)
    driver = procs([*DRIVER, "--ros-args", "--params-file", EXAMPLE["tamp_ur5_driver"],
                    "-p", f"robot_ip:={HOST}", "-p", f"mocap_server:={HOST}",
                    "-p", f"scene_file:={files['scene']}",
                    "-p", f"calibration_file:={files['calibration']}"], 43, "driver")
    wait_until(lambda: any(lvl == 0 for _, lvl, _, _ in diagnostics(probe, "arm")),
               "the arm to be ready")
    assert driver.poll() is None, driver.log_path.read_text()


# --- bad files -------------------------------------------------------------------------------
def _edited(package: str, old: str, new: str) -> str:
    text = EXAMPLE[package].read_text()
    assert old in text, old
    return text.replace(old, new)


def test_a_bad_value_in_a_file_stops_the_node_with_one_line_naming_it(tmp_path: Path) -> None:
    cases = {  # node, file text, the parameter named
        "planner": ("tamp-planner-node", _edited("tamp_planner", "seed: 0", "seed: -1"), "seed"),
        "bridge": ("tamp-sim-bridge", _edited("tamp_sim_bridge", "real_time_factor: 1.0",
                                              "real_time_factor: fast"), "real_time_factor"),
        "driver": ("tamp-ur5-driver", _edited("tamp_ur5_driver", "robot_ip: 192.0.2.10",
                                              "robot_ip: ''"), "robot_ip"),
        "unknown": ("tamp-planner-node", _edited("tamp_planner", "    seed: 0\n",
                                                 "    seed: 0\n    sed: 1\n"), "sed"),
        "empty list": ("tamp-sim-bridge", _edited("tamp_sim_bridge", "seed: 0", "seed: []"),
                       "seed")}
    running = {}
    for name, (exe, text, _) in cases.items():
        path = _write(tmp_path / f"{name.replace(' ', '_')}.yaml", text)
        running[name] = subprocess.Popen([BIN / exe, "--ros-args", "--params-file", path],
                                         env=ros_env(44), stdout=subprocess.DEVNULL,
                                         stderr=subprocess.PIPE, text=True)
    for name, proc in running.items():
        _, err = proc.communicate(timeout=60)
        lines = err.strip().splitlines()
        param = cases[name][2]
        assert proc.returncode == 2, (name, err)
        assert len(lines) == 1 and f"parameter '{param}'" in lines[0], (name, err)


def _bringup_error(capsys, tmp_path: Path, text: str | None, *flags: str) -> str:
    """bringup (in this process) given a params file: its one error line; nothing ran."""
    path = tmp_path / "missing.yaml" if text is None else _write(tmp_path / "p.yaml", text)
    record = tmp_path / "run.mcap"
    capsys.readouterr()
    code = bringup.main(["--scenario", "push-low", "--record", str(record), "--domain",
                         bringup_domain(45), "--params-file", str(path), *flags])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"bringup: error: --params-file {path}: "), err
    assert not record.exists()
    return err[0]


def test_bringup_refuses_a_bad_file_before_it_starts_anything(tmp_path: Path, capsys) -> None:
    bad_value = _section("tamp_planner", "time_limit_s: -5")
    started = time.monotonic()
    done = subprocess.run([*BRINGUP, "--scenario", "push-low", "--record",
                           str(tmp_path / "run.mcap"), "--params-file",
                           str(_write(tmp_path / "bad.yaml", bad_value))],
                          capture_output=True, text=True, timeout=60, env=ros_env(46))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"bringup: error: --params-file {tmp_path / 'bad.yaml'}: "
                               "tamp_planner: parameter 'time_limit_s'"), lines
    assert not (tmp_path / "run.mcap").exists() and done.stdout == ""
    assert time.monotonic() - started < 30
    cases = {  # file text -> what its one line says
        None: "cannot read",
        "tamp_planner: [\n": "not valid YAML",
        _section("tamp_planer", "dt: 0.25"): "section '/tamp_planer' names no node",
        _section("/**", "lookahead: false"): "tamp_sim_bridge: parameter 'lookahead'",
        _section("tamp_sim_bridge", "pose_rate_hz: 0"): "parameter 'pose_rate_hz'",
        _section("tamp_planner", "dt: 0.333"): "parameter 'dt'",
        (_section("/**", "seed: 1") + _section("tamp_planner", "dt: 0.5")
         + _section("/*", "seed: 2")): "section '/*' comes after tamp_planner's own",
    }
    for text, said in cases.items():
        assert said in _bringup_error(capsys, tmp_path, text), (text, said)


# --- a bringup with a file, end to end -------------------------------------------------------
def test_a_sim_bringup_takes_a_params_file(tmp_path: Path) -> None:
    text = (_section("/**", "physics.solver_iterations: 40")
            + _section("tamp_planner", "dt: 0.25\nseed: 7"))
    mcap = tmp_path / "run.mcap"
    done = subprocess.run([*BRINGUP, "--scenario", "push-low", "--seed", "3", "--record",
                           str(mcap), "--domain", bringup_domain(47), "--json",
                           "--params-file", str(_write(tmp_path / "run.yaml", text))],
                          capture_output=True, text=True, timeout=180, env=ros_env(47))
    assert done.returncode in (0, 1), done.stdout[-3000:] + done.stderr[-3000:]
    record = json.loads(done.stdout.strip().splitlines()[-1])
    assert record["seed"] == 3 and record["recording"] == [], record  # bringup's --seed
    assert "tamp_planner: seed 7 is replaced by bringup's own 3" in done.stderr
    dts = {status_values(msg).get("dt") for _, _, msg in Recording(mcap).messages([STATUS])}
    assert dts - {None} == {"0.2500"}, dts  # the file's planner setting, in every status
