"""Read a recording (MCAP, ROS 2 CDR) up to where it ends, whole or not.

The one MCAP reader of the recordings' readers: the recording check, `tamp calibrate`,
the snapshots and the crash tests. A run's file can end early: the recorder was killed
(no summary, no footer) or the disk filled up (the last chunk cut off); a damaged chunk
fails its CRC. A seeking reader starts from the footer and fails on
such a file before its first message; this one reads front to back, decodes every whole
message and says whether the file ended early.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

#: what a cut-off file raises, past its last whole record
_CUT = (EOFError, ValueError, OSError, AssertionError, struct.error)


class Recording:
    """One MCAP file; `messages()` yields its decoded messages, then `truncated` says
    whether it ended early."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.truncated = False

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time ns, decoded message) in file order; OSError if unreadable."""
        from mcap.exceptions import McapError
        from mcap.reader import NonSeekingReader
        from mcap_ros2.decoder import DecoderFactory

        with self.path.open("rb") as f:
            reader = NonSeekingReader(f, validate_crcs=True,
                                      decoder_factories=[DecoderFactory()])
            try:
                for _s, channel, message, decoded in reader.iter_decoded_messages(
                        topics=list(topics) if topics is not None else None,
                        log_time_order=False):
                    yield channel.topic, message.log_time, decoded
            except (McapError, *_CUT):
                self.truncated = True
