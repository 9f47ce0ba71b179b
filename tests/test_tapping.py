"""Tapping and steady-state ensembles: invariants, determinism across threads, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from test_deposit import assert_valid_deposit

import granjam
from granjam import Model


@pytest.fixture(scope="module")
def deposit_300():
    pos = granjam.random_initial(300, 10.0, seed=1)
    return granjam.deposit(pos, 10.0, seed=1, model=Model(delta=0.01))


@pytest.mark.parametrize("gamma", [0.173, 0.447, 1.0, 1.414])
@pytest.mark.parametrize("scale_from", [0.0, 0.5])
def test_taps_leave_valid_deposits(deposit_300, gamma, scale_from):
    p = deposit_300
    for seed in range(3):
        p = granjam.tap(p, gamma=gamma, seed=seed, model=Model(delta=0.01, scale_from=scale_from))
        assert len(p) == 300
        assert_valid_deposit(p)


def test_gamma_and_amplitude_are_the_same_tap(deposit_300):
    a = granjam.tap(deposit_300, gamma=0.5, seed=3, model=Model(delta=0.01))
    b = granjam.tap(deposit_300, amplitude=1.25, seed=3, model=Model(delta=0.01))
    assert a == b


def test_zero_mc_loops_and_weak_taps_change_little(deposit_300):
    # A gentle tap without disordering lets the disks fall back almost in place.
    p = granjam.tap(deposit_300, gamma=0.05, seed=0, model=Model(mc_loops=0, delta=0.01))
    assert np.median(np.abs(p.positions[:, 0] - deposit_300.positions[:, 0])) < 0.05


@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        (dict(amplitude=1.0), ValueError, "amplitude"),
        (dict(amplitude=0.5), ValueError, "amplitude"),
        (dict(gamma=0.0), ValueError, "gamma"),
        (dict(gamma=float("nan")), ValueError, "gamma"),
        (dict(gamma=0.3, amplitude=1.09), ValueError, "exactly one"),
        (dict(gamma=0.3, model=0.7), TypeError, "model"),
        (dict(gamma="0.3"), TypeError, "gamma"),
    ],
)
def test_bad_tap_parameters(deposit_300, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        granjam.tap(deposit_300, **kwargs)


SMALL = dict(
    n=150,
    width=8.0,
    equilibration_taps=3,
    production_taps=6,
    save_every=2,
    margin=1.0,
    model=Model(delta=0.02, mc_loops=5),
)


def test_steady_state_shapes_and_series():
    ens = granjam.steady_state(0.5, replicas=3, seed=4, **SMALL)
    assert len(ens.packings) == 3 * 3
    assert ens.saved["tap"].tolist() == [5, 7, 9] * 3
    assert ens.saved["replica"].tolist() == [0] * 3 + [1] * 3 + [2] * 3
    assert len(ens.series) == 3 * 10
    assert set(ens.series["phase"]) == {"initial", "equilibration", "production"}
    assert ens.gamma == pytest.approx(0.5)
    assert ens.model == Model(delta=0.02, mc_loops=5) and ens.protocol.replicas == 3
    assert "packings=9" in repr(ens) and len(repr(ens)) < 200  # a short repr, not every packing
    for p in ens.packings:
        assert_valid_deposit(p)
        assert p.positions.dtype == np.float64 and p.supports.dtype == np.int64
    # The series' arch counts are those of the saved packings.
    rows = ens.series.merge(ens.saved, on=["replica", "tap"])
    assert rows["arches"].tolist() == [len(granjam.arches(p)) for p in ens.packings]
    assert rows["phi"].tolist() == [granjam.packing_fraction(p, margin=1.0) for p in ens.packings]
    s = ens.summary()
    assert 0.6 < s["phi"] < 0.9


def test_steady_state_identical_whatever_the_threads():
    a = granjam.steady_state(0.7, replicas=4, seed=9, threads=1, **SMALL)
    b = granjam.steady_state(0.7, replicas=4, seed=9, threads=2, **SMALL)
    granjam.set_num_threads(3)
    try:
        c = granjam.steady_state(0.7, replicas=4, seed=9, **SMALL)
    finally:
        granjam.set_num_threads(None)
    assert a.packings == b.packings == c.packings
    assert a.series.equals(b.series) and a.series.equals(c.series)
    assert a.packings[0] != a.packings[3]  # replicas differ


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(production_taps=0), "production_taps"),
        (dict(save_every=7), "save_every"),
        (dict(save_every=0), "save_every"),
        (dict(equilibration_taps=-1), "equilibration_taps"),
        (dict(replicas=0), "replicas"),
        (dict(amplitude=1.0, gamma=None), "amplitude"),
    ],
)
def test_bad_steady_state_parameters(kwargs, match):
    args = dict(SMALL, gamma=0.5) | kwargs
    with pytest.raises(ValueError, match=match):
        granjam.steady_state(**args)


def test_steady_state_warns_when_phi_cannot_be_measured():
    # A box too small for the bulk window: phi is NaN in every row, and the call says so.
    with pytest.warns(RuntimeWarning, match="phi could not be measured"):
        ens = granjam.steady_state(
            1.0, n=10, width=5.0, equilibration_taps=2, production_taps=4, save_every=2, model=Model(delta=0.05)
        )
    assert ens.series["phi"].isna().all()
    with pytest.raises(ValueError):
        granjam.packing_fraction(ens.packings[0])
    with pytest.warns(RuntimeWarning, match="0 disks"):
        granjam.steady_state(
            1.0, n=0, width=5.0, equilibration_taps=1, production_taps=2, save_every=1, model=Model(delta=0.05)
        )
