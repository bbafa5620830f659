"""Paste each study's `tamp report` into README.md and docs/*.md, between its markers (run
from the repository root after committing a study's part):

    <!-- tamp report results/study [--level NAME] -->
    ...
    <!-- end report -->

tests/core/test_report.py checks that every block equals the report of the files."""

from __future__ import annotations

import re
from pathlib import Path

from tamp_planner.report import report

BLOCK = re.compile(r"(<!-- tamp report (\S+)((?: --level \S+)?) -->\n)(.*?)(<!-- end report -->)",
                   re.S)
PAGES = ["README.md", *sorted(str(p) for p in Path("docs").glob("*.md"))]


def level_of(options: str) -> str | None:
    """The --level of a block's options, if any."""
    return options.split()[-1] if options.strip() else None


def main() -> None:
    for page in PAGES:
        path = Path(page)
        text = BLOCK.sub(lambda m: m.group(1) + report(Path(m.group(2)), level=level_of(
            m.group(3))) + "\n" + m.group(5), path.read_text())
        path.write_text(text)
        for m in BLOCK.finditer(text):
            print(f"updated {m.group(2)}{m.group(3)} in {page}")


if __name__ == "__main__":
    main()
