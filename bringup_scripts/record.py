"""`python bringup_scripts/record.py ...` runs the main of `tamp_bringup.record`, as the console
script `tamp-record` does."""

import sys

from tamp_bringup.record import main

if __name__ == "__main__":
    sys.exit(main())
