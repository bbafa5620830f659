"""`python bringup_scripts/recording_check.py ...` runs the main of
`tamp_bringup.recording_check`, as the console script `tamp-recording-check` does."""

import sys

from tamp_bringup.recording_check import main

if __name__ == "__main__":
    sys.exit(main())
