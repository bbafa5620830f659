"""Paste each study's `tamp report` into README.md, between its markers (run from the
repository root after committing a study's part):

    <!-- tamp report results/study -->
    ...
    <!-- end report -->

tests/test_report.py checks that the README's blocks equal the report of the files."""

from __future__ import annotations

import re
from pathlib import Path

from tamp_planner.report import report

BLOCK = re.compile(r"(<!-- tamp report (\S+) -->\n)(.*?)(<!-- end report -->)", re.S)


def main() -> None:
    readme = Path("README.md")
    text = BLOCK.sub(lambda m: m.group(1) + report(Path(m.group(2))) + "\n" + m.group(4),
                     readme.read_text())
    readme.write_text(text)
    print("\n".join(f"updated {m.group(2)}" for m in BLOCK.finditer(text)))


if __name__ == "__main__":
    main()
