#!/bin/bash
# Issue 28's sweeps one after the other, each resumable (rerun this and it goes on where
# it stopped): the final study (section 4: the README's headline tables), Fig. 8 and
# clutter at scale (section 3), the regime map (section 1). Each commits nothing itself:
# gzip a partial cell's results.jsonl into its results.jsonl.gz and commit that, with its
# load.txt, as it comes (a cell whole gets its commit.txt from the sweep's own `keep`).
set -e
cd "$(dirname "$0")/.."
results/study-final/run.sh
results/fig8-scale/run.sh
results/regime/run.sh
