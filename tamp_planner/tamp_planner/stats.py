"""The statistics the studies report: intervals of a mean and of a success rate, and a
success rate in words.

Public, so that every table (`tamp sweep`, `tamp report`, a study's own script) computes
them alike.
"""

from __future__ import annotations

import math

import numpy as np


def ci95(values: np.ndarray) -> float:
    """Half-width of the 95% confidence interval of the mean of values (n,), normal
    approximation; 0 for fewer than two values."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return 0.0
    return float(1.96 * values.std(ddof=1) / math.sqrt(len(values)))


def wilson95(successes: int, n: int) -> tuple[float, float]:
    """95% Wilson interval (low, high) of a success rate of successes in n; (0, 0) for n
    = 0."""
    if n == 0:
        return 0.0, 0.0
    p, z = successes / n, 1.96
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def percent(k: int, n: int) -> str:
    """k of n as a percentage, whole where it is whole ("97%"), else to 0.1 ("99.5%": 199
    of 200 must not read as 100%)."""
    p = 100 * k / n
    return f"{p:.0f}%" if abs(p - round(p)) < 1e-9 else f"{p:.1f}%"
