"""Block standard errors of correlated chains."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam


def chains(values_by_replica):
    return pd.DataFrame(
        [dict(replica=r, tap=t, x=v) for r, vs in enumerate(values_by_replica) for t, v in enumerate(vs)]
    )


def test_block_of_one_is_the_naive_standard_error():
    rng = np.random.default_rng(1)
    t = chains([rng.normal(size=30), rng.normal(size=20)])
    assert granjam.block_sem(t, "x", 1) == pytest.approx(t["x"].std(ddof=1) / np.sqrt(len(t)))


def test_blocks_follow_tap_order_within_each_replica_and_drop_the_incomplete_tail():
    t = chains([[1, 1, 3, 3, 9], [5, 7, 5, 7]]).sample(frac=1.0, random_state=2)
    assert sorted(granjam.block_means(t, "x", 2).tolist()) == [1.0, 3.0, 6.0, 6.0]


def test_blocks_see_the_correlation_that_the_naive_error_misses():
    # A slowly drifting chain (AR(1) with coefficient 0.95): the naive error is far too small.
    rng = np.random.default_rng(3)
    runs = []
    for _ in range(4):
        x = np.zeros(400)
        for k in range(1, 400):
            x[k] = 0.95 * x[k - 1] + rng.normal()
        runs.append(x)
    t = chains(runs)
    assert granjam.block_sem(t, "x", 40) > 2.5 * granjam.block_sem(t, "x", 1)


def test_ensemble_summary_takes_a_block():
    ens = granjam.steady_state(1.0, n=60, width=6.0, equilibration_taps=1, production_taps=8, save_every=1, seed=1)
    naive, blocked = ens.summary(), ens.summary(block=4)
    assert naive["phi"] == blocked["phi"]
    rows = ens.series.merge(ens.saved, on=["replica", "tap"])
    assert naive["phi_sem"] == pytest.approx(rows["phi"].std(ddof=1) / np.sqrt(len(rows)))
    with pytest.raises(ValueError, match="block"):
        ens.summary(block=0)
