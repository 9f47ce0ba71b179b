"""Standard errors for correlated chains: successive packings of a tapping chain are
correlated (in the ordered regime their lag-1 autocorrelation at 5 taps is 0.75–0.95),
so the standard error of their mean must come from means of blocks of successive
packings, which are much closer to independent."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["block_means", "block_sem"]


def block_means(table: pd.DataFrame, column: str, block: int) -> np.ndarray:
    """Means of ``column`` over runs of ``block`` successive rows (ordered by ``tap``)
    of each ``replica`` of ``table``; an incomplete last run is dropped, and so are the
    NaN values (a block of NaNs gives no mean)."""
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    means = []
    for _, chain in table.sort_values(["replica", "tap"]).groupby("replica"):
        v = chain[column].to_numpy(dtype=float)
        for k in range(len(v) // block):
            chunk = v[k * block : (k + 1) * block]
            chunk = chunk[~np.isnan(chunk)]
            if len(chunk):
                means.append(chunk.mean())
    return np.array(means)


def block_sem(table: pd.DataFrame, column: str, block: int) -> float:
    """Standard error of the mean of ``column`` from :func:`block_means` (NaN with fewer
    than two blocks). ``block=1`` is the naive standard error of independent rows."""
    means = block_means(table, column, block)
    return float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) > 1 else float("nan")
