"""bringup's `--params-file FILE`, checked before any node starts.

Every node of the run (the planner node and the sim bridge or the UR5 driver) is given
the file (`--ros-args --params-file FILE`) and then bringup's own values, as `-p
NAME:=VALUE` and `-p NODE:NAME:=VALUE` (`processes.node_commands`), so those win over the
file. Here the file is read as rcl reads it (`tamp_planner.ros.params_file`), each node's
parameters are put together as the node will get them, bringup's included, and checked by
the node's own scheme. Any problem is one ValueError line naming the file (and the node
and parameter): the file cannot be read, is not YAML or not a parameter file, has a
section that names no node of the stack, sets a parameter a node does not know or a bad
value, or has another wildcard section (`/*`, `/**/NODE`) after the node's own and `/**`
that sets a value bringup sets itself (rcl would take the file's there). A value of the
file that bringup's own replaces is a warning.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from tamp_planner.ros.params import ParamError
from tamp_planner.ros.params_example import NODES, NodeScheme, scheme_of
from tamp_planner.ros.params_file import (
    ParamsFile,
    ParamsFileError,
    node_matches,
    rcl_value,
    read_params_file,
)
from tamp_planner.yamlfile import short_repr

from .processes import node_params


def _sections_name_nodes(given: ParamsFile) -> None:
    """Every section must match a node of the stack (a typo in a node's name otherwise
    goes unnoticed: rcl gives its values to no one)."""
    names = [s.node_name for s in NODES]
    for pattern in given.sections:
        if not any(node_matches(pattern, "/" + n) for n in names):
            raise ValueError(f"--params-file {given.path}: section '{pattern}' names no node "
                             f"of the stack ({', '.join(names)})")


def _with_own(given: ParamsFile, node: str, own: dict[str, object]) -> ParamsFile:
    """The file as the node gets it: bringup's own values after it, as `-p NAME:=VALUE`
    (section /**) and `-p NODE:NAME:=VALUE` (the node's own; `processes.node_commands`)."""
    run = ParamsFile(given.path, {p: dict(v) for p, v in given.sections.items()})
    run.add("/**", own)
    run.add(node, own)
    return run


def _check_node(given: ParamsFile, scheme: NodeScheme, pairs: list[tuple[str, str]]
                ) -> list[str]:
    """Check one node's parameters (the file's with bringup's own); returns warnings."""
    node, path = scheme.node_name, given.path
    own = {name: rcl_value(text) for name, text in pairs}
    run = _with_own(given, node, own)
    values = run.values_for(node)
    for name, value in own.items():
        if values[name] != value:
            raise ValueError(f"--params-file {path}: section '{run.origin(node, name)}' comes "
                             f"after {node}'s own (and /**) and sets {name}, which bringup "
                             "sets itself (rcl would take the file's value there): move it "
                             f"above them, or leave {name} out")
    try:
        scheme.parse(values)
    except ParamError as exc:
        from_file = exc.name in given.values_for(node)
        where = f"--params-file {path}: {node}" if from_file else f"{node} (bringup's own value)"
        raise ValueError(f"{where}: {exc}") from None
    return [f"--params-file {path}: {node}: {name} {short_repr(value)} is replaced by "
            f"bringup's own {short_repr(own[name])}"
            for name, value in given.values_for(node).items()
            if name in own and value != own[name]]


def check_params_file(args: argparse.Namespace, scene_file: Path) -> list[str]:
    """Check --params-file (if given) for every node of the run, bringup's own values
    included (see the module docstring); returns the warnings, raises ValueError."""
    if getattr(args, "params_file", None) is None:
        return []
    try:
        given = read_params_file(args.params_file)
    except ParamsFileError as exc:
        raise ValueError(f"--params-file {exc}") from None
    _sections_name_nodes(given)
    warnings = []
    for exe, pairs in node_params(args, scene_file).items():
        warnings += _check_node(given, scheme_of(exe), pairs)
    return warnings


__all__ = ["check_params_file"]
