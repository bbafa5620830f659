"""The ROS workspace ros_ws/ builds with colcon and its nodes run from the install tree.

One colcon build per module (build, install and log bases in a pytest tmp dir), then the
installed bridge is started as a ROS user would start it, `. install/setup.sh && exec
install/<pkg>/lib/<pkg>/<script>`, on its own ROS_DOMAIN_ID (70-71) with localhost-only
discovery, and watched from an in-process probe node: it publishes the tool pose, imports
its code from install/ (not the venv's editable install of the source tree), ends with 0 on
SIGINT and with 2 and one line on stderr given an unknown parameter. The build must not
write into the source tree.
"""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from geometry_msgs.msg import PoseStamped

from rostools import START_TIMEOUT_S, Probe, ros_env
from tamp_planner.ros.params_example import NODES, example_yaml

REPO = Path(__file__).resolve().parents[2]
WORKSPACE_SRC = REPO / "ros_ws" / "src"
COLCON = Path(sys.executable).parent / "colcon"
PACKAGES = ("tamp_planner", "tamp_sim_bridge", "tamp_ur5_driver", "tamp_bringup")
SCRIPTS = {"tamp_planner": ["tamp", "tamp-planner-node"],  #: console scripts of each setup.py
           "tamp_sim_bridge": ["tamp-sim-bridge"],
           "tamp_ur5_driver": ["tamp-ur5-driver"],
           "tamp_bringup": ["tamp-bringup", "tamp-record", "tamp-recording-check",
                            "tamp-replay", "tamp-snapshots", "tamp-soak-report"]}
PYTHON = f"python{sys.version_info.major}.{sys.version_info.minor}"
BUILD_TIMEOUT_S = 300.0
TOOL_POSE, FRAME = "/ur5/tool_pose", "table"  #: the topic contract of docs/ros.md's table


def source_snapshot() -> dict[str, int]:
    """mtime of every path under ros_ws/ and the package roots, where setuptools and colcon
    would leave build/, install/, log/, dist/ or a rewritten *.egg-info. The python modules
    themselves (edited by hand, only read by a build) are left out."""
    snap: dict[str, int] = {}
    for root in [REPO / "ros_ws", *(REPO / pkg for pkg in PACKAGES)]:
        for dirpath, dirnames, filenames in os.walk(root):
            here = Path(dirpath)
            if here.parent == REPO:
                dirnames[:] = [d for d in dirnames if d != here.name]
            for name in [".", *dirnames, *filenames]:
                path = here / name
                snap[str(path)] = path.lstat().st_mtime_ns
    return snap


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """The colcon build of ros_ws/: its base dir, install dir, the completed process and
    the source paths whose mtime it changed (or created or removed)."""
    base = tmp_path_factory.mktemp("colcon")
    assert COLCON.exists(), f"{COLCON} missing: `make env` installs ros_ws/requirements.txt"
    env = dict(os.environ, COLCON_HOME=str(base / "colcon_home"))
    before = source_snapshot()
    done = subprocess.run(
        [str(COLCON), "--log-base", str(base / "log"), "build",
         "--base-paths", str(WORKSPACE_SRC),
         "--build-base", str(base / "build"), "--install-base", str(base / "install")],
        cwd=base, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    after = source_snapshot()
    changed = sorted(p for p in set(before) | set(after) if before.get(p) != after.get(p))
    return {"base": base, "install": base / "install", "done": done, "changed": changed}


def sourced(install: Path, command: list[str]) -> list[str]:
    """`command` run as a ROS user would: from a shell that sourced install/setup.sh."""
    line = f". {shlex.quote(str(install / 'setup.sh'))} && exec {shlex.join(command)}"
    return ["bash", "-c", line]


def bridge_script(install: Path) -> Path:
    return install / "tamp_sim_bridge" / "lib" / "tamp_sim_bridge" / "tamp-sim-bridge"


@pytest.fixture
def scene_file(workspace, tmp_path: Path) -> Path:
    """push-low seed 0 as YAML, from the installed `tamp scene`."""
    assert workspace["done"].returncode == 0, "colcon build failed"
    install: Path = workspace["install"]
    tamp = install / "tamp_planner" / "lib" / "tamp_planner" / "tamp"
    done = subprocess.run(sourced(install, [str(tamp), "scene", "--scenario", "push-low",
                                            "--seed", "0"]),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "objects" in done.stdout, done.stderr
    path = tmp_path / "scene.yaml"
    path.write_text(done.stdout)
    return path


def test_colcon_builds_every_package_with_its_console_scripts(workspace) -> None:
    done, install = workspace["done"], workspace["install"]
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    for pkg in PACKAGES:
        assert f"Finished <<< {pkg}" in done.stdout, done.stdout[-4000:]
        for script in SCRIPTS[pkg]:
            path = install / pkg / "lib" / pkg / script
            assert path.is_file() and os.access(path, os.X_OK), path
        assert (install / pkg / "share" / pkg / "package.xml").is_file()
        assert (install / pkg / "share" / "ament_index" / "resource_index" / "packages"
                / pkg).is_file()
    assert (install / "tamp_ur5_driver" / "share" / "tamp_ur5_driver" / "config"
            / "calibration.example.yaml").is_file()
    for scheme in NODES:  # each node's example parameter file (params_example)
        installed = install / scheme.package / scheme.installed
        assert installed.read_text() == example_yaml(scheme), installed
    assert (install / "setup.sh").is_file()
    changed = workspace["changed"]
    assert changed == [], f"the build wrote into the source tree: {changed}"


def wait_while_running(proc: subprocess.Popen, log: Path, done: Callable[[], bool],
                       what: str, timeout_s: float = START_TIMEOUT_S) -> None:
    """Wait until done(), failing at once (with the node's output) if the node exits."""
    deadline = time.monotonic() + timeout_s
    while not done():
        assert proc.poll() is None, f"the node exited ({proc.returncode}):\n{log.read_text()}"
        assert time.monotonic() < deadline, f"{what}:\n{log.read_text()}"
        time.sleep(0.02)


def test_installed_bridge_publishes_from_the_install_tree(workspace, scene_file: Path,
                                                          probe_on, tmp_path: Path) -> None:
    install: Path = workspace["install"]
    domain = 70
    probe: Probe = probe_on(domain)
    probe.listen(PoseStamped, TOOL_POSE)
    # Every module the node imports leaves its .pyc under this prefix, at its source's
    # absolute path: a witness of where the running process took its code from.
    pycache = tmp_path / "pycache"
    env = ros_env(domain)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(pycache)
    log = tmp_path / "bridge.txt"
    cmd = sourced(install, [str(bridge_script(install)), "--ros-args",
                            "-p", f"scene_file:={scene_file}", "-p", "uncertainty:=none"])
    with open(log, "wb") as out:
        bridge = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
        try:
            wait_while_running(bridge, log, lambda: probe.publisher_count(TOOL_POSE) > 0,
                               f"no publisher matched on {TOOL_POSE}")
            wait_while_running(bridge, log, lambda: bool(probe.messages(TOOL_POSE)),
                               f"nothing heard on {TOOL_POSE}")
            _, tool = probe.messages(TOOL_POSE)[-1]
            assert tool.header.frame_id == FRAME
            bridge.send_signal(signal.SIGINT)
            code = bridge.wait(timeout=15)
        finally:
            if bridge.poll() is None:
                bridge.kill()
                bridge.wait(timeout=10)
    assert code == 0, log.read_text()

    prefix = Path(f"{pycache}{install.resolve()}")
    for pkg in ["tamp_sim_bridge", "tamp_planner"]:  # the node's package and what it imports
        cached = prefix / pkg / "lib" / PYTHON / "site-packages" / pkg
        assert list(cached.rglob("*.pyc")), f"{pkg} not imported from {install}"
    ours = [pyc for pyc in pycache.rglob("*.pyc") if set(PACKAGES) & set(pyc.parts)]
    elsewhere = [str(pyc) for pyc in ours if not pyc.is_relative_to(prefix)]
    assert elsewhere == [], "the installed node imported modules from outside install/"


def test_installed_bridge_rejects_an_unknown_parameter(workspace, scene_file: Path) -> None:
    install: Path = workspace["install"]
    cmd = sourced(install, [str(bridge_script(install)), "--ros-args",
                            "-p", f"scene_file:={scene_file}", "-p", "bogus:=1"])
    done = subprocess.run(cmd, env=ros_env(71), capture_output=True, text=True, timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and "bogus" in lines[0], done.stderr
