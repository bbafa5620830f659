"""`python bringup_scripts/snapshots.py ...` runs the main of `tamp_bringup.snapshots`, as
the console script `tamp-snapshots` does."""

import sys

from tamp_bringup.snapshots import main

if __name__ == "__main__":
    sys.exit(main())
