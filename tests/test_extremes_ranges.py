"""The ranges users push (issue 11, point 6 and 7): tap amplitudes from 1 + 1e-12 to
1e4, openings from 0.01 to beyond the box and at the walls, inputs of every dtype and
layout, and a long run whose invariants must not drift."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model

MODEL = Model(delta=0.05)


@pytest.fixture(scope="module")
def small() -> granjam.Packing:
    return granjam.deposit(granjam.random_initial(40, 6.0, seed=1), 6.0, MODEL, seed=1)


def min_gap(p: granjam.Packing) -> float:
    """The smallest centre distance minus one diameter (negative: an overlap)."""
    x = p.positions
    d = np.hypot(x[:, None, 0] - x[None, :, 0], x[:, None, 1] - x[None, :, 1])
    d[np.diag_indices(len(x))] = np.inf
    return float(d.min() - 1.0)


@pytest.mark.parametrize("amplitude", [1 + 1e-12, 1 + 1e-6, 1.03, 3.0, 100.0, 1e4])
def test_tap_amplitudes_from_barely_to_enormous(small, amplitude):
    for kernel in ("fast", "plain"):
        p = granjam.tap(small, amplitude=amplitude, model=MODEL.replace(kernel=kernel), seed=2)
        p.check_deposited()
        assert min_gap(p) > -1e-9


@pytest.mark.parametrize("aperture", [0.01, 0.5, 1.0, 2.0, 5.9, 6.0, 7.0, 1e3])
@pytest.mark.parametrize("center", [None, 0.0, 0.5, 6.0])
def test_openings_from_a_slit_to_beyond_the_box_and_at_the_walls(small, aperture, center):
    d = granjam.discharge(small, aperture, center, MODEL, seed=3)
    d.packing.check_deposited()
    assert d.avalanche_size + len(d.packing) == len(small)
    if aperture < 1.0 and center is None:
        # Narrower than a disk: only a disk exactly over it could leave, and none rests there.
        assert d.avalanche_size <= 1
    if aperture >= 2 * small.width:
        assert len(d.packing) == 0 and not d.jammed  # the whole base is open


@pytest.mark.parametrize(
    "convert",
    [
        lambda a: a.astype(np.float32),
        lambda a: np.array([[1, 2], [3, 3], [5, 1], [2, 5]], dtype=np.int64),  # integer coordinates
        lambda a: np.asfortranarray(a),
        lambda a: a[::-1][::-1],  # a view with negative strides underneath
        lambda a: np.ascontiguousarray(np.repeat(a, 2, axis=0)[::2]),
        lambda a: a.tolist(),
        lambda a: [tuple(r) for r in a],
    ],
    ids=["float32", "int64", "fortran", "reversed view", "strided", "list", "tuples"],
)
def test_inputs_of_every_dtype_and_layout(convert):
    base = np.array([[1.0, 1.5], [3.0, 2.5], [5.0, 0.5], [2.0, 4.0]])
    pos = convert(base)
    p = granjam.deposit(pos, 6.0, MODEL, seed=1)
    p.check_deposited()
    q = granjam.deposit(np.asarray(pos, dtype=np.float64), 6.0, MODEL, seed=1)
    assert p == q  # the layout changes nothing


@pytest.mark.parametrize("bad, exc", [(np.array([["a", "b"]]), TypeError), (np.zeros((2, 3)), ValueError),
                                      (np.array([[1.0, np.nan]]), ValueError), (object(), TypeError)])  # fmt: skip
def test_bad_inputs_are_named(bad, exc):
    with pytest.raises(exc):
        granjam.deposit(bad, 6.0, MODEL)


def test_ten_thousand_taps_keep_the_invariants_without_drift():
    # 10 000 taps of a small system; every 10th packing saved and checked: valid, and the
    # smallest gap between disks does not shrink as the taps accumulate.
    ens = granjam.steady_state(
        0.7, n=20, width=5.0, equilibration_taps=0, production_taps=10_000, save_every=10, seed=4,
        model=Model(delta=0.05), margin=0.5, progress=False,
    )  # fmt: skip
    assert len(ens.packings) == 1000
    gaps = np.array([min_gap(p) for p in ens.packings])
    for p in ens.packings[::50]:
        p.check_deposited()
    assert gaps.min() > -1e-9, gaps.min()
    # No growing overlap: the later half's worst gap is no worse than the earlier half's
    # (or than exact contact, to round-off).
    first, last = gaps[:500].min(), gaps[500:].min()
    assert last >= min(first, 0.0) - 1e-12, (first, last)
