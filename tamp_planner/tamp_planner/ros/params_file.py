"""ROS 2 parameter files (`--ros-args --params-file FILE`) read as rcl reads them, without
rclpy, so that a file can be checked before any node starts (bringup) and tested ROS-free.

The format is rcl's: a mapping of node names (or namespaces holding them, `ns: node:`)
whose `ros__parameters` hold the values, nested mappings giving dotted names
(`weights: {w_edge: 1}` is `weights.w_edge`, as the key `weights.w_edge` is). A node name
may be a wildcard: `/**` (or `**`) every node, `*` one name level, `/**/tamp_planner`.

What rcl does, and this module does too (each checked against rclpy in
tests/ros/test_params_files.py):
- values are typed by rcl's rules, not PyYAML's: a quoted value is text; y, yes, on, true
  (as written here, Capitalized or UPPER) are booleans, so are n, no, off, false; an
  integer is what C's strtol reads whole (`017` is octal 15, `0x10` is 16), a number what
  strtod reads whole (`1e3`, `08`, `inf`); everything else is text (`null` and `~` too).
  A list holds values of one type; an empty value is refused;
- the sections that match a node are applied in the order their patterns first appear on
  the command line (files and `-p` alike: `-p NAME:=VALUE` is a value of `/**`,
  `-p NODE:NAME:=VALUE` of the node's own section), the later winning; a section seen
  again keeps its place, its later values replacing. So a node's own section does not by
  itself win over `/**`: the one that first comes later does;
- aliases (`*anchor`) and a value where a node's name belongs are refused.

Every problem is a ParamsFileError: one line naming the file and the place.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

import yaml

from ..yamlfile import YamlFileError, key_name, read_yaml, short_repr

PARAMS_KEY = "ros__parameters"
_STR_TAG = "tag:yaml.org,2002:str"
_TRUE = {"y", "Y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"n", "N", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_INT = re.compile(r"\s*[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)")
_FLOAT = re.compile(r"\s*[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|inf(inity)?|nan)", re.I)
_HEX_FLOAT = re.compile(r"\s*[+-]?0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)"
                        r"([pP][+-]?\d+)?")
_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan, ".inf": math.inf,
            ".Inf": math.inf, ".INF": math.inf, "+.inf": math.inf, "+.Inf": math.inf,
            "+.INF": math.inf, "-.inf": -math.inf, "-.Inf": -math.inf, "-.INF": -math.inf}
_NAME_TOKEN = re.compile(r"[A-Za-z0-9_]+|\*\*?")
_INT64 = 1 << 63


class ParamsFileError(ValueError):
    """A parameter file cannot be read or is not one rcl takes; the message is one line."""


def rcl_scalar(text: str, quoted: bool = False) -> bool | int | float | str:
    """A YAML scalar typed as rcl types it (see the module docstring); quoted: text."""
    if quoted:
        return text
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    if _INT.fullmatch(text):
        digits = text.strip()
        sign, body = (-1, digits[1:]) if digits[0] == "-" else (1, digits.lstrip("+"))
        base = 16 if body[:2].lower() == "0x" else 8 if body.startswith("0") else 10
        value = sign * int(body, base)
        if -_INT64 <= value < _INT64:
            return value
    if text in _SPECIAL:
        return _SPECIAL[text]
    if _FLOAT.fullmatch(text):
        return float(text)
    if _HEX_FLOAT.fullmatch(text):
        return float.fromhex(text.strip())
    return text


def rcl_value(text: str) -> object:
    """The value of `-p NAME:=VALUE` as rcl types it (a scalar, or a `[...]` list)."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return text
    if isinstance(node, (yaml.ScalarNode, yaml.SequenceNode)):
        try:
            return _value(node, "-p", "value")
        except ParamsFileError:
            return text
    return text


def _scalar(node: yaml.ScalarNode) -> object:
    """A scalar node's value: explicitly `!!str` or quoted is text, else rcl_scalar."""
    implicit = yaml.SafeLoader.resolve(yaml.SafeLoader, yaml.ScalarNode, node.value,
                                       (True, False))
    explicit_str = node.tag == _STR_TAG and implicit != _STR_TAG
    return rcl_scalar(node.value, node.style in ("'", '"') or explicit_str)


def _value(node: yaml.Node, where: str, name: str) -> object:
    """A parameter's value: a scalar, or a list of scalars of one type."""
    if isinstance(node, yaml.ScalarNode):
        if node.value == "" and node.style is None:
            raise ParamsFileError(f"{where}: '{name}' has no value ('' for empty text)")
        return _scalar(node)
    if not isinstance(node, yaml.SequenceNode):
        raise ParamsFileError(f"{where}: '{name}' must be a value or a list")
    items = [_scalar(n) if isinstance(n, yaml.ScalarNode) else None for n in node.value]
    if any(i is None for i in items):
        raise ParamsFileError(f"{where}: '{name}' must be a list of values, not of lists")
    if len({type(i) for i in items}) > 1:
        raise ParamsFileError(f"{where}: '{name}' mixes types in one list ({short_repr(items)}"
                              "): rcl takes a list of one type")
    return items


@dataclass
class ParamsFile:
    """The sections of a parameter file in rcl's order: node pattern ('/tamp_planner',
    '/**') -> flat parameter name -> value."""

    path: str
    sections: dict[str, dict[str, object]] = field(default_factory=dict)

    def add(self, pattern: str, values: dict[str, object]) -> None:
        """Merge values into a section as rcl does: a known pattern keeps its place, its
        values are replaced; a new one goes last."""
        self.sections.setdefault(normal_pattern(pattern), {}).update(values)

    def matching(self, node: str) -> list[str]:
        """The patterns that apply to the node named `node` (in the root namespace)."""
        return [p for p in self.sections if node_matches(p, "/" + node.lstrip("/"))]

    def values_for(self, node: str) -> dict[str, object]:
        """The parameters the node is given, the later matching section winning."""
        return {k: v for p in self.matching(node) for k, v in self.sections[p].items()}

    def origin(self, node: str, name: str) -> str | None:
        """The pattern of the section whose value of `name` the node gets, if any."""
        found = [p for p in self.matching(node) if name in self.sections[p]]
        return found[-1] if found else None


def normal_pattern(pattern: str) -> str:
    """A node pattern as rcl keys it: '/' and its name tokens ('**' is '/**')."""
    return "/" + "/".join(t for t in pattern.split("/") if t)


def node_matches(pattern: str, fqn: str) -> bool:
    """Whether a node pattern ('/**', '/*', '/ns/name', '/**/name') matches the fully
    qualified node name fqn ('/tamp_planner')."""
    parts = []
    for token in normal_pattern(pattern).split("/")[1:]:
        parts.append("(/[^/]+)*" if token == "**" else "/[^/]+" if token == "*"
                     else "/" + re.escape(token))
    return re.fullmatch("".join(parts), fqn) is not None


def _line(node: yaml.Node) -> str:
    return f"line {node.start_mark.line + 1}"


def _key(node: yaml.Node) -> str:
    if not isinstance(node, yaml.ScalarNode):
        raise ParamsFileError(f"{_line(node)}: a key must be a name, not a list or mapping")
    return node.value


def _node_path(key: str, node: yaml.Node) -> list[str]:
    """A node or namespace key's name tokens; a bad name is an error."""
    tokens = [t for t in key.split("/") if t]
    if not tokens or not all(_NAME_TOKEN.fullmatch(t) for t in tokens):
        raise ParamsFileError(f"{_line(node)}: {key_name(key)} is not a node name or namespace "
                              "(letters, digits and _, or the wildcards * and **)")
    return tokens


def _flat(node: yaml.Node, prefix: str, out: dict[str, object]) -> None:
    """A ros__parameters mapping into flat names (nested mappings join with '.')."""
    if not isinstance(node, yaml.MappingNode):
        raise ParamsFileError(f"{_line(node)}: {PARAMS_KEY} must be a mapping of parameter "
                              "names to values")
    for knode, vnode in node.value:
        name = prefix + _key(knode)
        if isinstance(vnode, yaml.MappingNode):
            _flat(vnode, name + ".", out)
        else:
            out[name] = _value(vnode, _line(vnode), name)


def _walk(node: yaml.Node, path: list[str], into: ParamsFile) -> None:
    """A mapping of node names or namespaces, down to their ros__parameters."""
    for knode, vnode in node.value:
        key = _key(knode)
        if key == PARAMS_KEY:
            if not path:
                raise ParamsFileError(f"{_line(knode)}: {PARAMS_KEY} must be under a node's "
                                      "name")
            values: dict[str, object] = {}
            _flat(vnode, "", values)
            into.add("/".join(path), values)
        elif isinstance(vnode, yaml.MappingNode):
            _walk(vnode, path + _node_path(key, knode), into)
        else:
            raise ParamsFileError(f"{_line(vnode)}: {key_name(key)} must hold {PARAMS_KEY} "
                                  "(under a node's name) or the nodes of a namespace")


def _no_aliases(node: yaml.Node, seen: set[int]) -> None:
    """rcl refuses aliases; a node met twice is one."""
    stack = [node]
    while stack:
        n = stack.pop()
        if id(n) in seen:
            raise ParamsFileError(f"{_line(n)}: an alias (*name): rcl does not take them")
        seen.add(id(n))
        if isinstance(n, yaml.MappingNode):
            stack.extend(c for kv in n.value for c in kv)
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)


def parse_params_text(text: str, path: str = "<text>") -> ParamsFile:
    """A parameter file's text into its sections; ParamsFileError (without the file's name)
    for anything rcl would refuse or that is no parameter file."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(root, yaml.MappingNode):
        raise ParamsFileError("must be a mapping of node names to their ros__parameters")
    _no_aliases(root, set())
    out = ParamsFile(path)
    _walk(root, [], out)
    return out


def read_params_file(path: str | os.PathLike[str]) -> ParamsFile:
    """Read a parameter file; ParamsFileError naming the file and the problem (unreadable,
    not UTF-8, not YAML, not a parameter file)."""
    name = os.fspath(path)
    try:
        read_yaml(name)  # size, UTF-8, depth and the YAML itself, each in one line
        with open(name, encoding="utf-8") as f:
            return parse_params_text(f.read(), name)
    except YamlFileError as exc:
        raise ParamsFileError(f"{name}: {exc}") from None
    except ParamsFileError as exc:
        raise ParamsFileError(f"{name}: {exc}") from None
    except OSError as exc:
        raise ParamsFileError(f"{name}: cannot read: {getattr(exc, 'strerror', None) or exc}"
                              ) from None


__all__ = ["PARAMS_KEY", "ParamsFile", "ParamsFileError", "node_matches", "normal_pattern",
           "parse_params_text", "rcl_scalar", "rcl_value", "read_params_file"]
