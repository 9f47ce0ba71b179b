"""The pure-Python reference kernel against the Rust core: discharges through an
opening, and taps and discharges at the paper's step.

Both kernels get the same arguments and seeds and must reach the same result:
positions within 1e-9 (in practice bit for bit), identical supports, arches, exit
orders and move counts. Every reference result is also checked against the
invariants of a deposit (``Packing.check_deposited``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from reference_agreement import (  # noqa: E402
    RULES,
    assert_same_arches,
    assert_same_discharge,
    assert_same_packing,
    deposited,
)

import granjam  # noqa: E402
from granjam import Model  # noqa: E402
from granjam.discharging import discharge as rust_discharge  # noqa: E402
from granjam.packing import BASE, NONE, Packing  # noqa: E402

# ---------------------------------------------------------------------------
# Discharge through an opening
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("aperture", [1.5, 2.0, 2.5, 3.0])
@pytest.mark.parametrize("n, seed", [(60, 0), (60, 1), (90, 2), (120, 3)])
def test_discharge(n, seed, aperture):
    packing = deposited(n, 8.0, 0.03, seed)
    rust = rust_discharge(packing, aperture, seed=seed + 1, model=Model(delta=0.03, kernel="plain"))
    ref = reference.discharge(packing, aperture, seed=seed + 1, model=Model(delta=0.03, kernel="plain"))
    assert_same_discharge(rust, ref)
    assert ref.avalanche_size + len(ref.packing) == n
    assert ref.jammed == (ref.blocking_k > 0)


@pytest.mark.parametrize("move_order, support_loss", RULES)
@pytest.mark.parametrize("aperture, center", [(2.0, None), (2.5, 3.1)])
def test_discharge_with_each_rule_combination(move_order, support_loss, aperture, center):
    packing = deposited(80, 8.0, 0.03, 4)
    model = Model(delta=0.03, move_order=move_order, support_loss=support_loss, kernel="plain")
    assert_same_discharge(
        rust_discharge(packing, aperture, center, model, 5), reference.discharge(packing, aperture, center, model, 5)
    )


@pytest.mark.parametrize("n, seed, aperture", [(80, 6, 2.0), (100, 7, 2.5), (100, 1, 1.5)])
def test_discharge_after_removing_the_blocking_arch(n, seed, aperture):
    """The repeated protocol: break the blocking arch, let the flow go on."""
    rust_packing = ref_packing = deposited(n, 8.0, 0.03, seed)
    rust_remove = ref_remove = ()
    jams = 0
    for k in range(4):
        rust = rust_discharge(
            rust_packing, aperture, seed=k, remove=rust_remove, model=Model(delta=0.03, kernel="plain")
        )
        ref = reference.discharge(
            ref_packing, aperture, seed=k, remove=ref_remove, model=Model(delta=0.03, kernel="plain")
        )
        assert_same_discharge(rust, ref)
        if not ref.jammed:
            break
        jams += 1
        rust_packing, rust_remove = rust.packing, rust.blocking_arch
        ref_packing, ref_remove = ref.packing, ref.blocking_arch
    assert jams >= 1


def test_discharge_removing_disks_in_any_order_and_repeated():
    packing = deposited(60, 8.0, 0.03, 0)
    for remove in ([17, 3, 3, 40], np.array([5, 0], dtype=np.int32), [59]):
        rust = rust_discharge(packing, 2.0, seed=2, remove=remove, model=Model(delta=0.03, kernel="plain"))
        ref = reference.discharge(packing, 2.0, seed=2, remove=remove, model=Model(delta=0.03, kernel="plain"))
        assert_same_discharge(rust, ref)
        gone = set(np.unique(remove).tolist())
        assert not gone & set(ref.kept.tolist()) and not gone & set(ref.exited.tolist())
        assert len(ref.kept) + ref.avalanche_size + len(gone) == len(packing)


def test_discharge_hand_built():
    # A disk on two base disks whose centres are outside a gap of width 1 blocks it.
    single = Packing([[1.0, 0.5], [2.2, 0.5], [1.6, 1.3]], [[BASE, NONE], [BASE, NONE], [0, 1]], 5.0)
    rust = rust_discharge(single, 1.0, 1.6, model=Model(delta=0.01, kernel="plain"))
    ref = reference.discharge(single, 1.0, 1.6, model=Model(delta=0.01, kernel="plain"))
    assert_same_discharge(rust, ref)
    assert ref.avalanche_size == 0 and ref.jammed and ref.blocking_arch.tolist() == [2]
    # An opening as wide as the box empties it (but for a disk or two held by the walls).
    packing = deposited(60, 8.0, 0.03, 2)
    rust = rust_discharge(packing, 8.0, model=Model(delta=0.03, kernel="plain"))
    ref = reference.discharge(packing, 8.0, model=Model(delta=0.03, kernel="plain"))
    assert_same_discharge(rust, ref)
    assert len(ref.packing) <= 2


def test_discharge_rejects_what_the_core_rejects():
    packing = deposited(30, 8.0, 0.03, 1)
    loose = Packing([[3.0, 4.0]], [[NONE, NONE]], 6.0)
    bad = [
        ((packing, 0.0), {}),
        ((packing, math.nan), {}),
        ((packing, 2.0, 9.0), {}),
        ((packing, 2.0), {"model": 0.03}),
        ((packing, 2.0), {"remove": [30]}),
        ((packing, 2.0), {"remove": [1.5]}),
        ((loose, 2.0), {}),
        ((packing.positions, 2.0), {}),
    ]
    for args, kwargs in bad:
        kwargs = {"model": Model(kernel="plain")} | kwargs
        with pytest.raises((TypeError, ValueError)) as rust_error:
            rust_discharge(*args, **kwargs)
        with pytest.raises((TypeError, ValueError)) as ref_error:
            reference.discharge(*args, **kwargs)
        assert type(ref_error.value) is type(rust_error.value), (args, kwargs)


# ---------------------------------------------------------------------------
# At the paper's step
# ---------------------------------------------------------------------------


def test_taps_and_discharges_at_the_paper_step():
    """δ = 0.0062 (the default of every entry point): many more, smaller moves."""
    positions = granjam.random_initial(40, 6.0, seed=11, packing=0.35)
    rust, ref = (
        granjam.deposit(positions, 6.0, seed=11, model=Model(kernel="plain")),
        reference.deposit(positions, 6.0, seed=11, model=Model(kernel="plain")),
    )
    assert_same_packing(rust, ref)
    for k, gamma in enumerate([1.414, 0.5]):
        rust, ref = (
            granjam.tap(rust, gamma, seed=k, model=Model(kernel="plain")),
            reference.tap(ref, gamma, seed=k, model=Model(kernel="plain")),
        )
        assert_same_packing(rust, ref)
        assert_same_arches(rust, ref)
    for seed in (12, 13):
        packing = deposited(70, 8.0, 0.0062, seed)
        for aperture in (2.0, 2.5, 3.0):
            assert_same_discharge(
                rust_discharge(packing, aperture, seed=seed, model=Model(kernel="plain")),
                reference.discharge(packing, aperture, seed=seed, model=Model(kernel="plain")),
            )
