"""`python bringup_scripts/replay.py ...` runs the main of `tamp_bringup.replay`, as the console
script `tamp-replay` does."""

import sys

from tamp_bringup.replay import main

if __name__ == "__main__":
    sys.exit(main())
