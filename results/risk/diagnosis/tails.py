"""How heavy the outcomes' tail is, from actions.py's lines on stdin: how often the outcome
fell outside the range of its Q samples (an exact model of Q samples: 2/(Q+1)) and beyond
2, 3 and 4 of their standard deviations (a Gaussian: 4.6%, 0.27%, 0.006%).

    .venv/bin/python results/risk/diagnosis/actions.py push-high medium 0-39 \\
        | .venv/bin/python results/risk/diagnosis/tails.py
"""

from __future__ import annotations

import json
import sys

import numpy as np


def main() -> None:
    rows = [r for r in map(json.loads, sys.stdin) if not r.get("episode")]
    z, pit = np.abs([r["z"] for r in rows]), np.array([r["pit"] for r in rows])
    print(f"{len(rows)} actions")
    for k, axis in enumerate("xy"):
        outside = ((pit[:, k] == 0) | (pit[:, k] == 1)).mean()
        print(f"{axis}: outside the samples' range {100 * outside:.1f}%; beyond 2, 3, 4 std: "
              + ", ".join(f"{100 * (z[:, k] > s).mean():.1f}%" for s in (2, 3, 4)))


if __name__ == "__main__":
    main()
