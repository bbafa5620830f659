"""`python bringup_scripts/bringup.py ...` runs the main of `tamp_bringup.bringup`, as the console
script `tamp-bringup` does."""

import sys

from tamp_bringup.bringup import main

if __name__ == "__main__":
    sys.exit(main())
