"""`python bringup_scripts/preview.py ...` runs the main of `tamp_bringup.preview`."""

import sys

from tamp_bringup.preview import main

if __name__ == "__main__":
    sys.exit(main())
