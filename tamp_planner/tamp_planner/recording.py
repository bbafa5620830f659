"""Read a recording (MCAP, ROS 2 CDR) up to where it ends, whole or not.

The one MCAP reader of the recordings' readers: the recording check, `tamp calibrate`,
the snapshots, replay and the crash tests. A run's file can end early: the recorder was
killed (no summary, no footer) or the disk filled up (the last chunk cut off); a damaged
chunk fails its CRC. A seeking reader starts from the footer and fails on such a file
before its first message; this one reads the records front to back, with reads of exact
length (a record cut off is the end, not a short record), yields every whole message and
then says whether, and how, the file ended early.

`Recording.raw()` yields the messages as stored (CDR bytes, for replay);
`Recording.messages()` decodes them (mcap_ros2's decoder, no rclpy).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any, BinaryIO, NamedTuple

MCAP_MAGIC = b"\x89MCAP0\r\n"


class RecordedMessage(NamedTuple):
    """One message as stored: topic, schema name, offered QoS YAML, log time (ns), CDR
    bytes, and its channel's id."""

    topic: str
    schema_name: str
    qos_yaml: str
    log_time_ns: int
    data: bytes
    channel_id: int = 0


class ChannelInfo(NamedTuple):
    """What a channel says about its topic."""

    topic: str
    schema_name: str
    qos_yaml: str


class _ExactFile:
    """File wrapper whose ``read(n)`` returns exactly ``n`` bytes or raises EndOfFile.

    mcap's stream accepts short reads, so a record cut off by a kill would be returned
    with truncated data; this wrapper turns every short read into end-of-file, and refuses
    lengths beyond the end of the file without allocating them."""

    def __init__(self, handle: BinaryIO) -> None:
        self._handle = handle
        self._size = os.fstat(handle.fileno()).st_size

    def read(self, length: int) -> bytes:
        from mcap.exceptions import EndOfFile

        if length > self._size - self._handle.tell():
            raise EndOfFile()
        data = self._handle.read(length)
        if len(data) != length:
            raise EndOfFile()
        return data


class Recording:
    """One MCAP file. After (or during) an iteration: `truncated` says whether it ended (or
    was damaged) before its footer and `damage` how; `channels` maps each channel id seen
    to its ChannelInfo; `profile` is the header's. Iterating again re-reads the file. An
    unreadable file raises OSError; a compression mcap cannot read raises its
    UnsupportedCompressionError."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.truncated = False
        self.damage = ""
        self.profile: str | None = None
        self.channels: dict[int, ChannelInfo] = {}
        self._schemas: dict[int, Any] = {}
        self._channel_records: dict[int, Any] = {}

    def raw(self, topics: Iterable[str] | None = None) -> Iterator[RecordedMessage]:
        """The messages of `topics` (None: all) as stored, in file order."""
        from mcap.exceptions import EndOfFile, InvalidMagic, McapError
        from mcap.records import Channel, Header, Message, Schema
        from mcap.stream_reader import StreamReader

        wanted = None if topics is None else frozenset(topics)
        self.truncated, self.damage = False, ""
        with self.path.open("rb") as handle:
            records = StreamReader(_ExactFile(handle), validate_crcs=True).records
            try:
                for record in records:
                    if isinstance(record, Message):
                        info = self.channels.get(record.channel_id)
                        if info is not None and (wanted is None or info.topic in wanted):
                            yield RecordedMessage(info.topic, info.schema_name, info.qos_yaml,
                                                  record.log_time, bytes(record.data),
                                                  record.channel_id)
                    elif isinstance(record, Schema):
                        self._schemas[record.id] = record
                    elif isinstance(record, Channel):
                        schema = self._schemas.get(record.schema_id)
                        self._channel_records[record.id] = record
                        self.channels[record.id] = ChannelInfo(
                            record.topic, schema.name if schema else "",
                            record.metadata.get("offered_qos_profiles", ""))
                    elif isinstance(record, Header):
                        self.profile = record.profile
            except InvalidMagic:  # the magic after the footer is missing or wrong
                self.truncated, self.damage = True, "bad trailing magic"
            except (McapError, ValueError, EOFError, AssertionError, struct.error) as err:
                if type(err).__name__ == "UnsupportedCompressionError":
                    raise
                self.truncated = True
                self.damage = ("file ends before its footer" if isinstance(err, EndOfFile)
                               else f"damaged record: {err}")

    def stored_channel(self, channel_id: int) -> tuple[Any, Any]:
        """The (mcap Channel, Schema or None) records of a channel seen so far, as stored:
        its encoding, metadata, schema encoding and definition."""
        channel = self._channel_records[channel_id]
        return channel, self._schemas.get(channel.schema_id)

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time ns, decoded message) of `topics` (None: all) in file order."""
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict[int, Any] = {}
        for m in self.raw(topics):
            if m.channel_id not in decoders:
                channel = self._channel_records[m.channel_id]
                decoders[m.channel_id] = factory.decoder_for(
                    channel.message_encoding, self._schemas.get(channel.schema_id))
            decode = decoders[m.channel_id]
            if decode is not None:  # (a channel in an encoding other than cdr is skipped)
                yield m.topic, m.log_time_ns, decode(m.data)
