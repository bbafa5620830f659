"""The one argument parser of the command-line tools (`tamp`, bringup, replay, snapshots):
a bad flag is one line on stderr, `TOOL: error: REASON`, and exit status 2."""

from __future__ import annotations

import argparse
import sys
from typing import Any, NoReturn


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line (an argument's newline kept as \\n) and exit 2;
    tool: the name the line begins with (default: the first word of prog, so that a
    subcommand's parser, `parser_class=OneLineParser`, says its tool's name)."""

    def __init__(self, *args: Any, tool: str | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.tool = tool or self.prog.split()[0]

    def error(self, message: str) -> NoReturn:
        """Print `TOOL: error: MESSAGE` on one line and exit 2."""
        self.exit(2, f"{self.tool}: error: {message.replace(chr(10), chr(92) + 'n')}\n")


def fail(tool: str, reason: str) -> NoReturn:
    """The same line for an error found after parsing, then exit 2."""
    print(f"{tool}: error: {reason}", file=sys.stderr, flush=True)
    sys.exit(2)
