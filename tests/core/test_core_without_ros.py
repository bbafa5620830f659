"""The house rules, checked: the core never imports ROS (nor do the core's tests), nothing
outside the task modules asks which task a scene is, and the core has no import circle."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import tamp_planner

BLOCK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        root = name.split('.')[0]
        if root in ('rclpy', 'rosidl_runtime_py', 'geometry_msgs', 'std_msgs', 'sensor_msgs',
                    'visualization_msgs', 'diagnostic_msgs', 'builtin_interfaces'):
            raise ImportError('blocked ROS import: ' + name)
sys.meta_path.insert(0, Block())
"""
BLOCKER = BLOCK + """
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
# the node toolkit's parameter scheme is ROS-free too (the bridge's and driver's params use it),
# and so are the parameter files: the reader, the planner node's scheme, the examples
import tamp_planner.ros.params, tamp_sim_bridge.params, tamp_ur5_driver.params
import tamp_planner.ros.params_file, tamp_planner.ros.planner_params
from tamp_planner.ros.params_example import NODES, example_yaml
assert all(example_yaml(s) for s in NODES)
from tamp_planner.cli import main
sys.exit(main(['scene', '--scenario', 'push-high', '--seed', '1']))
"""

#: Where a task's name may be compared: the task package, whose families say what the rest
#: asks of them (a goal region, the words of a caption, the grasp).
TASK_MODULES = ("task/",)
TASK_NAMES = {"push", "clutter"}


def test_core_imports_and_runs_with_rclpy_blocked(tmp_path) -> None:
    out = subprocess.run([sys.executable, "-c", BLOCKER], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "task: push" in out.stdout


def _task_tests(tree: ast.AST) -> list[int]:
    """Lines comparing something with a task family's name (`x == "clutter"`, `in`...) or
    testing a name's prefix or suffix with one (`name.startswith("push")`)."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
            if any(isinstance(o, ast.Constant) and o.value in TASK_NAMES for o in operands):
                lines.append(node.lineno)
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr in ("startswith", "endswith")
              and any(isinstance(a, ast.Constant) and isinstance(a.value, str)
                      and any(n in a.value for n in TASK_NAMES) for a in node.args)):
            lines.append(node.lineno)
    return lines


def test_no_task_name_tests_outside_the_task_modules() -> None:
    roots = [Path(tamp_planner.__file__).parent]
    repo = roots[0].parents[1]
    roots += [repo / "tamp_sim_bridge" / "tamp_sim_bridge",
              repo / "tamp_ur5_driver" / "tamp_ur5_driver", repo / "tamp_bringup" / "tamp_bringup"]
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
    assert _task_tests(ast.parse('if name.startswith("push"): pass')) == [1]


def _imports(path: Path, module: str, modules: set[str]) -> set[str]:
    """The modules of `modules` that `module` (its file `path`) imports at run time, at its
    top or inside a function (a lazy import closes a circle too); not those imported only
    for type checking (`if TYPE_CHECKING:`)."""
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found: set[str] = set()
    skip: set[int] = set()
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            parts = package.split(".")
            base = ".".join(parts[: len(parts) - node.level + 1]) if node.level else ""
            target = ".".join(p for p in (base, node.module or "") if p)
            for alias in node.names:
                full = f"{target}.{alias.name}"
                found.add(full if full in modules else target)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return (found & modules) - {module}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while component[-1:] != [v]:
                component.append(stack.pop())
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_core_has_no_import_circle() -> None:
    """world holds its task family and the families name the world only as a type: no
    module of tamp_planner imports one that imports it back, lazily or not."""
    root = Path(tamp_planner.__file__).parent
    files = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {m: _imports(p, m, set(files)) for m, p in files.items()}
    assert "tamp_planner.task" in graph["tamp_planner.world"]  # the check sees an edge
    assert _cycles(graph) == []
    assert _cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]


#: the roots of what a core test must not import, lazily or not
ROS_ROOTS = ("rclpy", "rostools", "tamp_planner.ros.interface", "tamp_planner.ros.planner_node",
             "tamp_sim_bridge.bridge_node", "tamp_ur5_driver.driver_node")


def test_the_cores_tests_need_no_ros() -> None:
    """tests/core is collected (every module and conftest imported) with ROS blocked, and
    none of its tests imports ROS inside a function either: they run where only the core's
    dependencies are installed."""
    root = Path(__file__).resolve().parents[2]
    collect = ("import pytest; sys.exit(pytest.main(['--collect-only', '-q', '-p', "
               "'no:cacheprovider', 'tests/core']))")
    out = subprocess.run([sys.executable, "-c", BLOCK + collect], capture_output=True,
                         text=True, timeout=300, cwd=root)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert " tests collected" in out.stdout or " test collected" in out.stdout
    lazy = []
    for path in (root / "tests" / "core").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            lazy += [f"{path.name}:{node.lineno} {n}" for n in names
                     if n.startswith(ROS_ROOTS) or n.split(".")[0].endswith("_msgs")]
    assert lazy == []
