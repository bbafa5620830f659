"""Paste each study's `tamp report` into README.md and docs/*.md, between its markers (run
from the repository root after committing a study's part):

    <!-- tamp report results/study [--level NAME] [--adaptivity] -->
    ...
    <!-- end report -->

(--adaptivity: the adaptivity section `tamp report` prints after the tables.)

tests/core/test_report.py checks that every block equals the report of the files."""

from __future__ import annotations

import re
from pathlib import Path

from tamp_planner.report import adaptivity_report, report

BLOCK = re.compile(r"(<!-- tamp report (\S+)((?: --level \S+)?)((?: --adaptivity)?) -->\n)"
                   r"(.*?)(<!-- end report -->)", re.S)
PAGES = ["README.md", *sorted(str(p) for p in Path("docs").glob("*.md"))]


def level_of(options: str) -> str | None:
    """The --level of a block's options, if any."""
    return options.split()[-1] if options.strip() else None


def block(m: re.Match) -> str:
    """A block's report, between its markers."""
    d, level = Path(m.group(2)), level_of(m.group(3))
    text = adaptivity_report(d, level=level) if m.group(4) else report(d, level=level)
    return m.group(1) + text + "\n" + m.group(6)


def main() -> None:
    for page in PAGES:
        path = Path(page)
        text = BLOCK.sub(block, path.read_text())
        path.write_text(text)
        for m in BLOCK.finditer(text):
            print(f"updated {m.group(2)}{m.group(3)}{m.group(4)} in {page}")


if __name__ == "__main__":
    main()
