#!/bin/bash
# A second draw of results/calibration/step_stamps/run.sh at a true b of 0.15, on an idle
# machine: its records here, its MCAPs in runs/calibration/step_stamps_idle/.
set -euo pipefail
SET=step_stamps_idle LEVELS=015 exec "$(dirname "$0")/../step_stamps/run.sh"
