"""The example parameter files of the nodes, generated from their schemes (no rclpy here).

    python -m tamp_planner.ros.params_example           # rewrite the examples that differ
    python -m tamp_planner.ros.params_example --check   # exit 1 naming any that differ

Each node of the stack that takes parameters (`NODES`: the planner node, the sim bridge,
the UR5 driver) has an example in its package, `config/<stem>.params.yaml` (the planner's
in `params/`, see NODES), installed under share/<package>/config. It is written from the
node's typed scheme (the dataclass of `tamp_planner.ros.params` fields), so it cannot
drift: every parameter with a comment from its `doc` and its default, set to that default
(a REQUIRED one to an example value, and said to be required); where the node takes
planner settings, every setting of `tamp_planner.config` by its flat name with its note
(the `#:` comment above its field) and its default, commented out, since an unset setting
takes the scene task's default.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import importlib
import inspect
import json
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import config as config_module
from ..cliargs import OneLineParser
from ..config import PlannerConfig, flat_settings
from ..task import FAMILIES
from .params import NONE_AS_ZERO, node_defaults
from .params_file import PARAMS_KEY, ParamsFileError, parse_params_text

WIDTH = 96  #: comment lines are wrapped to this width
_CLASSES = (("PlannerConfig", ""), ("CostWeights", "weights."), ("PhysicsConfig", "physics."))


@dataclass(frozen=True)
class NodeScheme:
    """A node that takes parameters: its package, executable, the module of its scheme
    (with NODE_NAME, the scheme class and its parse_params), its example's stem and the
    package's folder that holds it (installed under share/<package>/config in any case)."""

    package: str
    executable: str
    module: str
    schema_name: str
    stem: str
    folder: str = "config"

    def _module(self) -> Any:
        return importlib.import_module(self.module)

    @property
    def schema(self) -> type:
        """The scheme's dataclass."""
        return getattr(self._module(), self.schema_name)

    @property
    def node_name(self) -> str:
        """The node's name: its section in a parameter file."""
        return self._module().NODE_NAME

    def parse(self, raw: dict[str, object]) -> object:
        """The node's own validation of raw values (loads what they name); ParamError."""
        return self._module().parse_params(raw)

    @property
    def example(self) -> str:
        """The example's path in the package's folder."""
        return f"{self.folder}/{self.stem}.params.yaml"

    @property
    def installed(self) -> str:
        """The example's path in an install prefix (as a ROS package keeps it)."""
        return f"share/{self.package}/config/{self.stem}.params.yaml"


#: the planner's example is in tamp_planner/params/, not config/: a folder config/ there
#: would be taken for the module tamp_planner.config (a namespace package) by any Python
#: started in the repository's root (`python -m ...`)
NODES = (
    NodeScheme("tamp_planner", "tamp-planner-node", "tamp_planner.ros.planner_params",
               "PlannerNodeParams", "planner_node", "params"),
    NodeScheme("tamp_sim_bridge", "tamp-sim-bridge", "tamp_sim_bridge.params", "BridgeParams",
               "sim_bridge"),
    NodeScheme("tamp_ur5_driver", "tamp-ur5-driver", "tamp_ur5_driver.params", "DriverParams",
               "ur5_driver"),
)


def scheme_of(executable: str) -> NodeScheme:
    """The scheme of a node by its executable (tamp-sim-bridge)."""
    return next(s for s in NODES if s.executable == executable)


# --- what a scheme declares ------------------------------------------------------------------
def param_fields(schema: type) -> list[dataclasses.Field]:
    """The fields made with `param(...)`, in order."""
    return [f for f in dataclasses.fields(schema) if "required" in f.metadata]


def settings_prefix(schema: type) -> str | None:
    """The prefix of the planner settings the scheme takes ('' all), or None for none."""
    group = [f for f in dataclasses.fields(schema) if "settings" in f.metadata]
    return group[0].metadata["settings"] if group else None


def setting_names(schema: type) -> list[str]:
    """The planner settings the scheme takes, by flat name."""
    prefix = settings_prefix(schema)
    return [] if prefix is None else [k for k in flat_settings(PlannerConfig())
                                      if k.startswith(prefix)]


def declared_names(schema: type) -> list[str]:
    """Every parameter the scheme declares: its fields, then its planner settings."""
    return [f.name for f in param_fields(schema)] + setting_names(schema)


def _comment_above(lines: list[str], index: int) -> str:
    """The `#:` comment lines right above lines[index], joined."""
    found = []
    while index > 0 and lines[index - 1].strip().startswith("#:"):
        index -= 1
        found.append(lines[index].strip()[2:].strip())
    return " ".join(reversed(found))


def setting_notes() -> dict[str, str]:
    """Each planner setting's note: the `#:` comment above its field in tamp_planner.config;
    a field without one shares the note above it (n_min and n_max have one note)."""
    source = inspect.getsource(config_module)
    lines, tree = source.splitlines(), ast.parse(source)
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    notes: dict[str, str] = {}
    for name, prefix in _CLASSES:
        note = ""
        for stmt in classes[name].body:
            if isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name) \
                    and stmt.target.id not in ("weights", "physics"):
                note = _comment_above(lines, stmt.lineno - 1) or note
                notes[prefix + stmt.target.id] = note
    return notes


# --- writing ---------------------------------------------------------------------------------
def yaml_value(value: object) -> str:
    """A value as a parameter file writes it, typed by rcl as the value is (1.0 a number,
    '""' text)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    text = str(value)
    if not text:
        return '""'
    try:
        plain = parse_params_text(f"n:\n  {PARAMS_KEY}:\n    k: {text}\n").sections["/n"]["k"]
    except (ParamsFileError, KeyError, ValueError):
        plain = None
    return text if plain == text and text.strip() == text else json.dumps(text)


def _comment(text: str, indent: str) -> list[str]:
    return textwrap.wrap(text, WIDTH, initial_indent=indent + "# ",
                         subsequent_indent=indent + "#   ", break_on_hyphens=False)


def _param_lines(f: dataclasses.Field, indent: str) -> list[str]:
    doc, example = f.metadata["doc"], f.metadata["example"]
    if f.metadata["required"]:
        return ["", *_comment(f"REQUIRED (no default; the value here is an example): {doc}",
                              indent), f"{indent}{f.name}: {yaml_value(example)}"]
    value = yaml_value(f.default if example is None else example)
    return ["", *_comment(f"{doc} (default {value})", indent), f"{indent}{f.name}: {value}"]


def _setting_default(name: str, value: object) -> str:
    """A setting's value as a file writes it; None as the 0 that stands for it."""
    if value is None and name in NONE_AS_ZERO:
        return yaml_value(NONE_AS_ZERO[name])
    return yaml_value(value)


def _setting_lines(name: str, note: str, indent: str, own: dict[str, object]) -> list[str]:
    """A setting's note and default, then the setting itself, commented out, at the node's
    own default where `own` (`params.node_defaults`) holds one."""
    value = flat_settings(PlannerConfig())[name]
    default = _setting_default(name, value)
    tasks = [f"{t.name} task: {_setting_default(name, t.defaults[name])}"
             for t in FAMILIES.values() if name in t.defaults]
    said = f"default {default}" + (", standing for None" if value is None else "")
    if name in own:
        default = _setting_default(name, own[name])
        tasks.append(f"this node: {default}, over any task's")
    where = f"; {', '.join(tasks)}" if tasks else ""
    return ["", *_comment(f"{note} ({said}{where})", indent), f"{indent}# {name}: {default}"]


def _header(scheme: NodeScheme) -> list[str]:
    prefix = settings_prefix(scheme.schema)
    lines = [
        f"{scheme.executable} (node {scheme.node_name}): its parameters, as a ROS 2 parameter "
        f"file. Generated from {scheme.module}.{scheme.schema_name} by `python -m "
        "tamp_planner.ros.params_example`: change the scheme and rerun it, not this file.",
        "",
        f"Use: {scheme.executable} --ros-args --params-file {scheme.stem}.params.yaml [-p "
        "NAME:=VALUE ...], or tamp-bringup --params-file FILE (one file may hold the "
        "sections of several nodes, and /** for all; bringup's own flags win over it).",
        "",
        "Each parameter is set to its default, a REQUIRED one to an example value. Values "
        "are typed as rcl types them: 1.0 is a number, \"1.0\" text; a number parameter "
        "takes an integer too.",
    ]
    if prefix is not None:
        which = f"settings {prefix}*" if prefix else "settings"
        lines += ["", f"The planner {which} of tamp_planner.config, by flat name, are "
                      "commented out: unset, each takes the scene task's default (said "
                      "where a task has its own)"
                      + (", or this node's own where it has one" if node_defaults(
                          scheme.schema) else "") + "; uncomment one to set it."]
    return [c.rstrip() for line in lines for c in (_comment(line, "") if line else ["#"])]


def _shared_notes(names: list[str]) -> dict[str, str]:
    """Each setting's note, a note shared with the setting above said once (n_min, n_max)."""
    notes, out, first = setting_notes(), {}, {}
    for name in names:
        first.setdefault(notes[name], name)
        out[name] = notes[name] if first[notes[name]] == name else f"see {first[notes[name]]}"
    return out


def example_yaml(scheme: NodeScheme) -> str:
    """The example parameter file of a node, from its scheme."""
    schema, indent = scheme.schema, "    "
    lines = [*_header(scheme), f"{scheme.node_name}:", f"  {PARAMS_KEY}:"]
    for f in param_fields(schema):
        lines += _param_lines(f, indent)
    names = setting_names(schema)
    if names:
        lines += ["", f"{indent}# --- planner settings (tamp_planner.config), commented out ---"]
        own = node_defaults(schema)
        for name, note in _shared_notes(names).items():
            lines += _setting_lines(name, note, indent, own)
    return "\n".join(lines) + "\n"


def source_root() -> Path:
    """The source tree this module is in (the repository, with a folder per package)."""
    return Path(__file__).resolve().parents[3]


def example_path(root: Path, scheme: NodeScheme) -> Path:
    """Where a node's example lies in the source tree."""
    return root / scheme.package / scheme.example


def stale_examples(root: Path) -> list[Path]:
    """The examples under root that differ from (or miss) their generated text."""
    return [example_path(root, s) for s in NODES
            if not example_path(root, s).is_file()
            or example_path(root, s).read_text(encoding="utf-8") != example_yaml(s)]


def write_examples(root: Path) -> list[Path]:
    """Rewrite the examples that differ; returns those written."""
    written = stale_examples(root)
    for s in NODES:
        path = example_path(root, s)
        if path in written:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(example_yaml(s), encoding="utf-8")
    return written


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = OneLineParser(tool="params_example",
                      description="Write each node's example parameter file from its scheme.")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 naming each example that differs")
    p.add_argument("--root", type=Path, default=None,
                   help="the source tree (default: the one this module is in)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Entry point: 0 (written, or up to date), 1 (--check: some differ), 2 (bad root)."""
    args = _parse_args(argv)
    root = args.root or source_root()
    if not all((root / s.package / "setup.py").is_file() for s in NODES):
        print(f"params_example: error: {root} is not the source tree (no "
              f"{NODES[0].package}/setup.py); give --root", file=sys.stderr)
        return 2
    if args.check:
        stale = stale_examples(root)
        for path in stale:
            print(f"params_example: {path.relative_to(root)} differs from its scheme; run "
                  "python -m tamp_planner.ros.params_example", file=sys.stderr)
        return 1 if stale else 0
    for path in write_examples(root):
        print(f"wrote {path.relative_to(root)}")
    return 0


__all__ = ["NODES", "NodeScheme", "declared_names", "example_path", "example_yaml", "main",
           "param_fields", "scheme_of", "setting_names", "setting_notes", "settings_prefix",
           "source_root", "stale_examples", "write_examples", "yaml_value"]

if __name__ == "__main__":
    sys.exit(main())
