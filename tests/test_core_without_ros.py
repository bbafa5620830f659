"""The house rules, checked: the core never imports ROS, and nothing outside the task
modules asks which task a scene is."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import tamp_planner

BLOCKER = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        root = name.split('.')[0]
        if root in ('rclpy', 'rosidl_runtime_py', 'geometry_msgs', 'std_msgs', 'sensor_msgs',
                    'visualization_msgs', 'diagnostic_msgs', 'builtin_interfaces'):
            raise ImportError('blocked ROS import: ' + name)
sys.meta_path.insert(0, Block())
try:
    import rclpy
    sys.exit('the blocker let rclpy through')
except ImportError:
    pass
import importlib, pkgutil, tamp_planner
core = [m.name for m in pkgutil.walk_packages(tamp_planner.__path__, 'tamp_planner.')
        if not m.name.startswith('tamp_planner.ros')]
for name in core:
    importlib.import_module(name)
assert 'tamp_planner.task.clutter' in core and len(core) > 20, core
# the node toolkit's parameter scheme is ROS-free too (the bridge's and driver's params use it)
import tamp_planner.ros.params, tamp_sim_bridge.params, tamp_ur5_driver.params
from tamp_planner.cli import main
sys.exit(main(['scene', '--task', 'push-high', '--seed', '1']))
"""

#: Where a task's name may be compared: the task package, and the scene schema that lists
#: the families (scene.GOAL_REGION) and the generators that produce them.
TASK_MODULES = ("task/",)
TASK_NAMES = {"push", "clutter"}


def test_core_imports_and_runs_with_rclpy_blocked(tmp_path) -> None:
    out = subprocess.run([sys.executable, "-c", BLOCKER], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "task: push" in out.stdout


def _task_tests(tree: ast.AST) -> list[int]:
    """Lines comparing something with a task family's name (`x == "clutter"`, `in`...)."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            if any(isinstance(o, ast.Constant) and o.value in TASK_NAMES for o in operands):
                lines.append(node.lineno)
    return lines


def test_no_task_name_tests_outside_the_task_modules() -> None:
    roots = [Path(tamp_planner.__file__).parent]
    repo = roots[0].parents[1]
    roots += [repo / "tamp_sim_bridge" / "tamp_sim_bridge",
              repo / "tamp_ur5_driver" / "tamp_ur5_driver", repo / "bringup_scripts"]
    found = []
    for root in roots:
        for path in root.rglob("*.py"):
            rel = path.relative_to(roots[0]).as_posix() if root == roots[0] else path.name
            if rel.startswith(TASK_MODULES):
                continue
            found += [f"{path.name}:{n}" for n in _task_tests(ast.parse(path.read_text()))]
    assert found == []
    # and the check does see one
    assert _task_tests(ast.parse('if scene.task == "clutter": pass')) == [1]
