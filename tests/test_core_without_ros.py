"""The core never imports ROS: it must import and run with rclpy blocked."""

from __future__ import annotations

import subprocess
import sys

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
import importlib, os, pkgutil, tamp_planner
for m in pkgutil.iter_modules([os.path.dirname(tamp_planner.__file__)]):
    if not (m.name.endswith('_node') or m.name.startswith('ros_')):
        importlib.import_module('tamp_planner.' + m.name)
from tamp_planner.cli import main
sys.exit(main(['scene', '--task', 'push-high', '--seed', '1']))
"""


def test_core_imports_and_runs_with_rclpy_blocked(tmp_path) -> None:
    out = subprocess.run([sys.executable, "-c", BLOCKER], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "task: push" in out.stdout
