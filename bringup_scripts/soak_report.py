"""`python bringup_scripts/soak_report.py ...` runs the main of
`tamp_bringup.soak_report`, as the console script `tamp-soak-report` does."""

import sys

from tamp_bringup.soak_report import main

if __name__ == "__main__":
    sys.exit(main())
