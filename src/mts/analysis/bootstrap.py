"""Confidence intervals by the percentile bootstrap over trials (seeded, so a table is
reproducible bit for bit)."""

from __future__ import annotations

import numpy as np

RESAMPLES = 10000
LEVEL = 0.95


def mean_ci(values, seed: int = 0, resamples: int = RESAMPLES, level: float = LEVEL) -> tuple[float, float, float]:
    """(mean, low, high): the sample mean and the percentile-bootstrap interval of the mean.
    NaNs are dropped; an empty sample gives NaNs."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return (float("nan"),) * 3
    draws = np.random.default_rng(seed).integers(0, x.size, size=(resamples, x.size))
    means = x[draws].mean(axis=1)
    tail = 100 * (1 - level) / 2
    low, high = np.percentile(means, [tail, 100 - tail])
    return float(x.mean()), float(low), float(high)
