"""YAML files read for the loaders (scenes, calibrations): one-line reasons, no traceback.

`read_yaml(path)` reads at most MAX_BYTES, insists on UTF-8 text and parses one YAML
document with PyYAML's safe loader, plus what the safe loader lets through:

- nesting deeper than MAX_DEPTH levels (PyYAML's composer recurses: a few thousand `[`
  end in a RecursionError);
- an alias inside the node it names (a self-containing value), and aliases that expand to
  more than MAX_VALUES values (the "billion laughs");
- a value that YAML's own constructors fail on (`!!int abc`, `!!timestamp 2020-13-45`);
- a plain value continued by a line that looks like a key with no space after its colon
  (`  task:push` under `name: a` silently makes the name "a task:push", and the scene
  then misses its task).

Every failure is a YamlFileError whose message is one line, e.g. "not valid YAML: line 3
column 7: mapping values are not allowed here", "not UTF-8 text (byte 0xd7 at line 1)",
"nested too deeply: more than 32 levels at line 1 column 33".
"""

from __future__ import annotations

import os
import re
import reprlib
from typing import Any

import yaml
from yaml.composer import ComposerError
from yaml.constructor import ConstructorError

MAX_BYTES = 1 << 20  #: a scene or calibration file is a few KiB
MAX_DEPTH = 32  #: nesting levels (a scene needs 5)
MAX_VALUES = 100_000  #: values once aliases are expanded

#: a continuation line of a plain value that reads like a key missing the space after ':'
_KEY_LIKE = re.compile(r"^\s*([A-Za-z_][\w.-]*:[^\s/][^\s]*)")


class YamlFileError(ValueError):
    """A file is not one readable YAML document; the message is one line."""

    def __init__(self, problem: str) -> None:
        super().__init__(one_line(problem))


def one_line(text: object) -> str:
    """The text with every run of whitespace (newlines included) made one space."""
    return " ".join(str(text).split())


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 2, 4, 4, 3
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 40, 40, 40


def short_repr(value: object, limit: int = 80) -> str:
    """repr() cut to at most `limit` characters: safe on huge, deep or self-containing
    values."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def key_name(key: object) -> str:
    """A mapping key as a field name: itself if a short printable string, else its short
    repr (a key can be a number, null, or text with a newline in it)."""
    if isinstance(key, str) and key.isprintable() and " " not in key and 0 < len(key) <= 40:
        return key
    return short_repr(key)


def type_name(value: object) -> str:
    """What a parsed YAML value is, in YAML's words (mapping, list, string, ...)."""
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean",
             int: "an integer", float: "a number", type(None): "null"}
    return names.get(type(value), type(value).__name__)


def _mark(mark: yaml.Mark | None) -> str:
    return "" if mark is None else f"line {mark.line + 1} column {mark.column + 1}: "


class _Loader(yaml.SafeLoader):
    """The safe loader with a depth limit, no recursive aliases and constructor errors
    that say where."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._open_anchors: list[str] = []

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open_anchors:
                raise ComposerError(None, None, f"alias *{event.anchor} is inside the value "
                                    "it names", event.start_mark)
            return super().compose_node(parent, index)
        if self._depth >= MAX_DEPTH:
            raise _TooDeep(event.start_mark)
        anchor = getattr(event, "anchor", None)
        self._depth += 1
        self._open_anchors.append(anchor)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open_anchors.pop()

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, AttributeError, OverflowError, KeyError,
                IndexError) as exc:
            raise ConstructorError(None, None, f"cannot make a {node.tag.rsplit(':', 1)[-1]} "
                                   f"of {short_repr(node.value)} ({exc})",
                                   node.start_mark) from None


class _TooDeep(Exception):
    def __init__(self, mark: yaml.Mark) -> None:
        self.mark = mark


def _check_nodes(root: yaml.Node, text: str) -> None:
    """Refuse key-like continuation lines and alias bombs (see the module docstring)."""
    lines = text.splitlines()
    size: dict[int, int] = {}  # expanded values under each node, by id
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in size:
            continue
        if isinstance(node, yaml.ScalarNode):
            if node.style is None and node.end_mark.line > node.start_mark.line:
                for n in range(node.start_mark.line + 1, min(node.end_mark.line + 1,
                                                             len(lines))):
                    found = _KEY_LIKE.match(lines[n])
                    if found:
                        raise YamlFileError(
                            f"not valid YAML: line {n + 1} column {found.start(1) + 1}: "
                            f"{short_repr(found[1])} continues the value above it (a ':' "
                            "needs a space after it, and a key the indentation of its "
                            "neighbours)")
            size[id(node)] = 1
            continue
        children = ([c for kv in node.value for c in kv] if isinstance(node, yaml.MappingNode)
                    else list(node.value))
        if not done:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in size)
            continue
        size[id(node)] = 1 + sum(size.get(id(c), 1) for c in children)
        if size[id(node)] > MAX_VALUES:
            raise YamlFileError(f"not valid YAML: {_mark(node.start_mark)}expands to more "
                                f"than {MAX_VALUES} values through its aliases")


def parse_yaml(text: str) -> Any:
    """One YAML document from text (None for an explicit null); YamlFileError otherwise,
    "is empty" when the text holds no document."""
    loader = None
    try:
        loader = _Loader(text)  # reads the text at once: an unacceptable character is here
        node = loader.get_single_node()
        if node is None:
            raise YamlFileError("is empty (no YAML document)")
        _check_nodes(node, text)
        return loader.construct_document(node)
    except _TooDeep as exc:
        raise YamlFileError(f"nested too deeply: more than {MAX_DEPTH} levels at "
                            f"{_mark(exc.mark).rstrip(': ')}") from None
    except RecursionError:
        raise YamlFileError(f"nested too deeply (more than {MAX_DEPTH} levels)") from None
    except yaml.MarkedYAMLError as exc:
        problem = ", ".join(p for p in (exc.context, exc.problem) if p) or "malformed"
        raise YamlFileError(f"not valid YAML: {_mark(exc.problem_mark or exc.context_mark)}"
                            f"{problem}") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        char = f"#x{exc.character:04x}" if isinstance(exc.character, int) else "character"
        raise YamlFileError(f"not valid YAML: line {line} column {column}: unacceptable "
                            f"{char}: {exc.reason}") from None
    except yaml.YAMLError as exc:
        raise YamlFileError(f"not valid YAML: {exc}") from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml(path: str | os.PathLike[str], max_bytes: int = MAX_BYTES) -> Any:
    """Read and parse one YAML file; YamlFileError (one line) for anything wrong with it,
    an unreadable file included."""
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except (OSError, ValueError) as exc:
        raise YamlFileError(f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if len(data) > max_bytes:
        raise YamlFileError(f"is larger than {max_bytes // 1024} KiB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise YamlFileError(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line})"
                            ) from None
    return parse_yaml(text)


__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_VALUES", "YamlFileError", "key_name", "one_line",
           "parse_yaml", "read_yaml", "short_repr", "type_name"]
