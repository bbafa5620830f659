"""The fake cells of the preflight tests (test_preflight.py), and a script that prints what
`bringup --check` says on each of them (the outputs in docs/robot.md): `results/preflight/
run.sh` runs it into results/preflight/outputs.md, with the fakes on 127.0.0.1.

A healthy cell is test_ur5_driver's `cell` with the gripper activated: the fake controller
(its TCP at the scene's gripper start), the fake Robotiq (STA 3) and fake Motive serving the
scene's objects with 20 ms of latency. Each `Case` withholds one thing a check looks at.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import yaml
from fakes._net import HOST
from fakes.natnet_server import FakeNatNetServer
from fakes.robotiq import FakeRobotiq
from fakes.ur_controller import FakeURController
from test_ur5_driver import BRINGUP, CALIBRATION, base_tcp_pose, mocap_body

from tamp_planner.scenarios import make_scene
from tamp_planner.scene import Scene

Cell = tuple[FakeURController, FakeRobotiq, FakeNatNetServer]
LINE = re.compile(r"^(ok|FAILED) +(.+?): (.*)$")
UR5_CHECKS = ["scene", "calibration", "ROS domain", "UR controller", "control program",
              "RTDE rate", "gripper", "motion capture", "rigid body 'object'"]


@contextmanager
def fake_cell(scene: Scene, activated: bool = True) -> Iterator[Cell]:
    """The fake controller, gripper (activated or not) and Motive of a scene."""
    gx, gy, gyaw = scene.gripper.pose
    bodies = {o.name: mocap_body(*o.pose[:2], o.half_height, o.pose[2]) for o in scene.objects}
    with FakeURController(pose=base_tcp_pose(gx, gy, gyaw)) as ur, \
            FakeRobotiq(activated=activated) as grip, \
            FakeNatNetServer(bodies, latency_s=0.02) as motive:
        yield ur, grip, motive


@dataclass(frozen=True)
class Case:
    """A cell that withholds one thing: the check that must fail, a word of its reason."""

    name: str
    withhold: Callable[[Cell, Path], None]  #: applied to the fakes and calibration file
    fails: str  #: the check that fails
    reason: str  #: what its line says
    also: tuple[str, ...] = ()  #: checks that fail with it (they need what is withheld)
    activated: bool = True  #: the fake gripper starts activated


def _rename_body(cell: Cell, _: Path) -> None:
    motive = cell[2]
    with motive.lock:
        motive.bodies = {"box": motive.bodies["object"]}


def _untrack(cell: Cell, _: Path) -> None:
    cell[2].untracked = {"object"}


def _set(index: int, **values: object) -> Callable[[Cell, Path], None]:
    def withhold(cell: Cell, _: Path) -> None:
        for name, value in values.items():
            setattr(cell[index], name, value)
    return withhold


def _bad_field(_: Cell, calibration: Path) -> None:
    cal = yaml.safe_load(calibration.read_text())
    cal["limits"]["max_linear_speed"] = -0.3
    calibration.write_text(yaml.safe_dump(cal))


CASES = [
    Case("missing rigid body", _rename_body, "rigid body 'object'", "not among Motive's"),
    Case("body not tracked", _untrack, "rigid body 'object'", "not tracked"),
    Case("protective stop", lambda cell, _: cell[0].protective_stop(), "UR controller",
         "PROTECTIVE_STOP", also=("control program",)),
    Case("program not running", _set(0, start_programs=False), "control program",
         "did not start"),
    Case("gripper not activated", lambda cell, _: None, "gripper", "not activated",
         activated=False),
    Case("slow RTDE stream", _set(0, rtde_every=4), "RTDE rate", "expected 125 Hz"),
    Case("slow NatNet stream", _set(2, send_every=4), "motion capture", "lost on the way",
         also=("rigid body 'object'",)),
    Case("bad calibration field", _bad_field, "calibration", "limits.max_linear_speed"),
]


def check_cmd(files: dict[str, Path], *extra: str) -> list[str]:
    """bringup --robot ur5 --check against the fakes, 1 s measurements."""
    return BRINGUP + ["--robot", "ur5", "--robot-ip", HOST, "--mocap-server", HOST,
                      "--calibration", str(files["calibration"]), "--scene", str(files["scene"]),
                      "--check", "--check-seconds", "1", *extra]


@dataclass
class Result:
    """What a check printed: exit status, each check's line, the JSON record."""

    code: int
    stdout: str
    stderr: str
    lines: dict[str, tuple[bool, str]]  #: name -> (ok, what follows the name)
    record: dict | None


def run_check(cmd: list[str], env: dict[str, str] | None = None, cwd: Path | None = None,
              timeout_s: float = 90.0) -> Result:
    """Run a check; its lines by check name, and its JSON record if it printed one."""
    done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=timeout_s)
    lines = {}
    for text in done.stdout.splitlines():
        found = LINE.match(text)
        if found:
            lines[found[2]] = (found[1] == "ok", found[3])
    last = (done.stdout.strip().splitlines() or [""])[-1]
    record = json.loads(last) if last.startswith("{") else None
    return Result(done.returncode, done.stdout, done.stderr, lines, record)


# --- the script: the outputs of docs/robot.md ------------------------------------------------
def _show(title: str, cmd: list[str], cwd: Path) -> str:
    result = run_check(cmd, cwd=cwd)
    shown = " ".join(["python", "bringup_scripts/bringup.py", *cmd[len(BRINGUP):]])
    return (f"### {title}\n\n```\n$ {shown}\n{result.stdout.rstrip()}\n"
            f"(exit status {result.code})\n```\n")


def main() -> int:
    """Print the check's output on a healthy fake cell, on each Case, and of the sim."""
    scene = make_scene("push-low", 0)
    out = ["# `bringup --check` against the fakes (tests/ros/preflight_cases.py)\n"]
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        files = {"scene": Path("scene.yaml"), "calibration": Path("my_cell.yaml")}
        (cwd / "scene.yaml").write_text(scene.to_yaml())
        for case in [None, *CASES]:
            (cwd / "my_cell.yaml").write_text(yaml.safe_dump(CALIBRATION))
            with fake_cell(scene, case is None or case.activated) as cell:
                if case is not None:
                    case.withhold(cell, cwd / "my_cell.yaml")
                out.append(_show(case.name if case else "healthy", check_cmd(files), cwd))
        sim = BRINGUP + ["--robot", "sim", "--scenario", "push-low", "--seed", "0", "--check",
                         "--check-seconds", "1"]
        out.append(_show("sim", sim, cwd))
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
