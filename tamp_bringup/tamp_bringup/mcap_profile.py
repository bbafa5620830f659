"""Helpers for writing and reading MCAP files in the ``ros2`` profile, the way rosbag2 does.

* :func:`message_definition` builds the ``ros2msg`` schema text that rosbag2's MCAP storage
  plugin stores (``rosbag2_storage_mcap/src/message_definition_cache.cpp``).
* :func:`qos_to_yaml` / :func:`qos_from_yaml` write and read the ``offered_qos_profiles``
  channel metadata (``rosbag2_storage/src/rosbag2_storage/qos.cpp``).

This module imports rclpy lazily (only :func:`qos_from_yaml` and :func:`resolve_message_class`
need it), so the schema helpers work without a ROS environment.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from rclpy.qos import QoSProfile

#: Separator line rosbag2 writes between concatenated definitions (80 '=').
SEPARATOR = "=" * 80

# The regexes and primitive set below mirror rosbag2_storage_mcap's message_definition_cache.cpp.
_TYPENAME_RE = re.compile(r"^([a-zA-Z][a-zA-Z0-9_]*)/((?:msg|srv)/)?([a-zA-Z][a-zA-Z0-9_]*)$")
_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
# rosbag2 lists 14 primitives; 'wstring' is added here so that a wstring field does not make the
# lookup fail (rosbag2 would fall back to an IDL schema, which mcap_ros2 cannot decode).
_PRIMITIVES = frozenset(
    [
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string", "wstring",
    ]
)
_MAX_DEPTH = 50

#: ``RMW_DURATION_INFINITE`` as rosbag2 serializes it: {sec, nsec}.
INFINITE_SEC_NSEC = (9223372036, 854775807)
# Values that older RMWs (Foxy) reported for "infinite"; rosbag2 maps them back to infinite.
_LEGACY_INFINITES = {
    (9223372036, 854775807),
    (0x7FFFFFFF, 0xFFFFFFFF),
    (0x7FFFFFFF, 0x7FFFFFFF),
}
_INFINITE_NS = 9223372036854775807

# rmw enum value -> rosbag2 (rmw/qos_string_conversions.h) name, per policy.
_POLICY_NAMES: dict[str, dict[int, str]] = {
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {
        0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available",
    },
    "durability": {
        0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown",
        4: "best_available",
    },
    "liveliness": {
        0: "system_default", 1: "automatic", 2: "manual_by_node", 3: "manual_by_topic",
        4: "unknown", 5: "best_available",
    },
}
_UNKNOWN_VALUE = {"history": 3, "reliability": 3, "durability": 3, "liveliness": 4}


class DefinitionNotFoundError(LookupError):
    """A ``.msg`` file for a type (or one of its nested types) could not be found."""


# --------------------------------------------------------------------------------------------
# message definitions
# --------------------------------------------------------------------------------------------

def ament_prefixes() -> list[str]:
    """Return the install prefixes to search: ``AMENT_PREFIX_PATH``, else ``sys.prefix``."""
    raw = os.environ.get("AMENT_PREFIX_PATH", "")
    prefixes = [p for p in raw.split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        prefixes.append(sys.prefix)  # pip wheels install share/<pkg>/ under the venv prefix
    return prefixes


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """Split ``pkg/msg/Type`` or ``pkg/Type`` into ``(pkg, 'msg', Type)``."""
    match = _TYPENAME_RE.match(type_name)
    if not match:
        raise DefinitionNotFoundError(f"type name not understood: {type_name!r}")
    return match.group(1), (match.group(2) or "msg/").rstrip("/"), match.group(3)


@cache
def _load_msg_text(type_name: str, prefixes: tuple[str, ...]) -> str:
    """Return the raw ``.msg`` text of ``type_name`` found under one of ``prefixes``."""
    package, namespace, name = split_type_name(type_name)
    for prefix in prefixes:
        path = Path(prefix, "share", package, namespace, f"{name}.msg")
        if path.is_file():
            with open(path, encoding="utf-8", newline="") as handle:
                return handle.read()
    raise DefinitionNotFoundError(f"no .msg file for {type_name} under {list(prefixes)}")


def msg_dependencies(text: str, package: str) -> list[str]:
    """Return the non-primitive field types used in ``text``, sorted like rosbag2's std::set.

    Relative names (``Header`` inside std_msgs) are qualified with ``package``.
    """
    found: set[str] = set()
    for field_type in _FIELD_TYPE_RE.findall(text):
        if field_type in _PRIMITIVES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def message_definition(type_name: str) -> str:
    """Return the full ``ros2msg`` definition of ``type_name`` exactly as rosbag2 writes it.

    The type's own ``.msg`` text, then for every nested non-builtin type (each once, depth
    first) a newline, a line of 80 '=', a line ``MSG: pkg/Type`` and that type's ``.msg`` text.
    Like rosbag2, nested types of one message are visited in sorted name order.

    :raises DefinitionNotFoundError: if a ``.msg`` file is missing.
    """
    prefixes = tuple(ament_prefixes())
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise DefinitionNotFoundError(f"max recursion depth resolving {type_name}")
        text = _load_msg_text(name, prefixes)
        result = text
        for dep in msg_dependencies(text, split_type_name(name)[0]):
            if dep not in seen:
                seen.add(dep)
                result += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep, depth - 1)
        return result

    return append(type_name, _MAX_DEPTH)


def resolve_message_class(type_name: str) -> Any:
    """Import the Python message class for ``pkg/msg/Type`` (``importlib`` of ``pkg.msg``).

    :raises ImportError: if the package or class does not exist.
    """
    try:
        package, namespace, name = split_type_name(type_name)
    except DefinitionNotFoundError as err:
        raise ImportError(str(err)) from err
    module = importlib.import_module(f"{package}.{namespace}")
    try:
        return getattr(module, name)
    except AttributeError as err:
        raise ImportError(f"{package}.{namespace} has no type {name}") from err


# --------------------------------------------------------------------------------------------
# QoS <-> offered_qos_profiles YAML
# --------------------------------------------------------------------------------------------

def _duration_sec_nsec(duration: Any) -> tuple[int, int]:
    """Split an rclpy Duration (or int ns) into rmw's (sec, nsec)."""
    nanoseconds = duration if isinstance(duration, int) else int(duration.nanoseconds)
    return nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000


def _policy(policy: str, value: Any, int_enums: bool) -> str:
    """Format one enum policy value the way rosbag2's yaml encoder does."""
    number = int(value)
    if int_enums:
        return str(number)
    return _POLICY_NAMES[policy].get(number, "unknown")


def _profile_lines(qos: Any, int_enums: bool) -> list[str]:
    """Return the YAML lines (without list dash/indent) for one QoS profile."""
    lines = [
        f"history: {_policy('history', qos.history, int_enums)}",
        f"depth: {int(qos.depth)}",
        f"reliability: {_policy('reliability', qos.reliability, int_enums)}",
        f"durability: {_policy('durability', qos.durability, int_enums)}",
    ]
    for key in ("deadline", "lifespan"):
        sec, nsec = _duration_sec_nsec(getattr(qos, key))
        lines += [f"{key}:", f"  sec: {sec}", f"  nsec: {nsec}"]
    lines.append(f"liveliness: {_policy('liveliness', qos.liveliness, int_enums)}")
    sec, nsec = _duration_sec_nsec(qos.liveliness_lease_duration)
    lines += ["liveliness_lease_duration:", f"  sec: {sec}", f"  nsec: {nsec}"]
    avoid = "true" if qos.avoid_ros_namespace_conventions else "false"
    lines.append(f"avoid_ros_namespace_conventions: {avoid}")
    return lines


def qos_to_yaml(profiles: Iterable[Any], int_enums: bool = False) -> str:
    """Serialize QoS profiles to the ``offered_qos_profiles`` string rosbag2 (Jazzy) writes.

    ``profiles`` holds ``rclpy.qos.QoSProfile`` or ``TopicEndpointInfo`` objects (their
    ``qos_profile`` is used). The output is byte-for-byte what yaml-cpp's ``YAML::Dump`` gives
    for rosbag2's encoder: a block sequence of maps, no trailing newline, durations as
    ``{sec, nsec}`` (infinite = 9223372036 / 854775807). Jazzy (metadata version 9) writes the
    enum policies as names (``keep_last``, ``best_effort``...); ``int_enums=True`` writes the
    older integer form (rmw enum values, metadata version <= 8: Humble/Iron).
    """
    chunks = []
    for item in profiles:
        qos = getattr(item, "qos_profile", item)
        lines = _profile_lines(qos, int_enums)
        chunks.append("\n".join(["- " + lines[0]] + ["  " + line for line in lines[1:]]))
    return "\n".join(chunks) if chunks else "[]"


def _enum_value(policy: str, raw: Any) -> int:
    """Parse an enum policy given as an int (<= v8) or a name (v9); unknown names -> UNKNOWN."""
    if isinstance(raw, bool):
        raise TypeError(f"bad {policy} value {raw!r}")
    if isinstance(raw, int):
        return raw
    text = str(raw).strip().lower()
    if text.lstrip("-").isdigit():
        return int(text)
    for number, name in _POLICY_NAMES[policy].items():
        if name == text:
            return number
    return _UNKNOWN_VALUE[policy]


def _policy_enum(cls: Any, policy: str, raw: Any) -> Any:
    """Return rclpy enum ``cls`` for ``raw``; unknown or unsupported values -> SYSTEM_DEFAULT."""
    value = _enum_value(policy, raw)
    if value == _UNKNOWN_VALUE[policy] or value not in cls._value2member_map_:
        value = 0
    return cls(value)


def _duration_from(raw: Any) -> Any:
    """Build an rclpy Duration from ``{sec, nsec}``, mapping every 'infinite' encoding back."""
    from rclpy.duration import Duration, Infinite

    raw = raw or {}
    sec, nsec = int(raw.get("sec", 0)), int(raw.get("nsec", 0))
    if (sec, nsec) in _LEGACY_INFINITES or sec * 1_000_000_000 + nsec >= _INFINITE_NS:
        return Infinite
    return Duration(seconds=sec, nanoseconds=nsec)


def parse_qos_yaml(text: str) -> list[Mapping[str, Any]]:
    """Parse an ``offered_qos_profiles`` string into a list of dicts (empty list if none)."""
    import yaml

    if not text or not text.strip():
        return []
    data = yaml.safe_load(text)
    if data is None:
        return []
    if isinstance(data, dict):
        data = [data]
    if not isinstance(data, list) or not all(isinstance(d, dict) for d in data):
        raise ValueError("offered_qos_profiles is not a YAML list of maps")
    return data


def qos_from_yaml(text: str, default_depth: int = 10) -> QoSProfile:
    """Return the first profile of an ``offered_qos_profiles`` string as an rclpy QoSProfile.

    Accepts both the name (Jazzy) and integer (older) enum forms. Infinite durations map back
    to ``rclpy.duration.Infinite``. A history that is not keep_last/keep_all (discovered remote
    publishers report ``unknown``, depth 0) becomes keep_last(``default_depth``), like rosbag2's
    ``default_history()``; unknown reliability/durability/liveliness become system_default.
    An empty string gives ``QoSProfile(depth=default_depth)``.
    """
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )

    profiles = parse_qos_yaml(text)
    if not profiles:
        return QoSProfile(depth=default_depth)
    raw = profiles[0]
    history = _enum_value("history", raw.get("history", 1))
    depth = int(raw.get("depth", 0) or 0)
    if history not in (1, 2) or (history == 1 and depth <= 0):
        history, depth = 1, default_depth

    return QoSProfile(
        history=HistoryPolicy(history),
        depth=max(depth, 1),
        reliability=_policy_enum(ReliabilityPolicy, "reliability", raw.get("reliability", 1)),
        durability=_policy_enum(DurabilityPolicy, "durability", raw.get("durability", 2)),
        deadline=_duration_from(raw.get("deadline")),
        lifespan=_duration_from(raw.get("lifespan")),
        liveliness=_policy_enum(LivelinessPolicy, "liveliness", raw.get("liveliness", 1)),
        liveliness_lease_duration=_duration_from(raw.get("liveliness_lease_duration")),
        avoid_ros_namespace_conventions=bool(raw.get("avoid_ros_namespace_conventions", False)),
    )


def type_hash_string(type_hash: Any) -> str:
    """Format an rclpy ``TypeHash`` as rosbag2's ``topic_type_hash`` (``RIHS01_<hex>``), or ''."""
    version = int(getattr(type_hash, "version", -1))
    value = bytes(getattr(type_hash, "value", b""))
    if version <= 0 or not any(value):
        return ""
    return f"RIHS{version:02d}_{value.hex()}"


__all__ = [
    "INFINITE_SEC_NSEC",
    "SEPARATOR",
    "DefinitionNotFoundError",
    "ament_prefixes",
    "message_definition",
    "msg_dependencies",
    "parse_qos_yaml",
    "qos_from_yaml",
    "qos_to_yaml",
    "resolve_message_class",
    "split_type_name",
    "type_hash_string",
]
