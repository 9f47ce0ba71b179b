"""The pure-Python reference kernel against the Rust core: taps, chained and under
every rule combination, and the arches of the tapped packings.

Both kernels get the same arguments and seeds and must reach the same result:
positions within 1e-9 (in practice bit for bit), identical supports, arches, exit
orders and move counts. Every reference result is also checked against the
invariants of a deposit (``Packing.check_deposited``)."""

from __future__ import annotations

import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from reference_agreement import (  # noqa: E402
    RULES,
    assert_same_arches,
    assert_same_packing,
    deposited,
)

import granjam  # noqa: E402
from granjam import Model, _core  # noqa: E402
from granjam.reference.rng import Rng  # noqa: E402

# ---------------------------------------------------------------------------
# Taps (and the arches of every tapped packing)
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("gamma", [0.2, 0.5, 1.0, 1.414])
@pytest.mark.parametrize("scale_from", [0.0, 0.5])
@pytest.mark.parametrize("seed", [0, 1])
def test_chained_taps(gamma, scale_from, seed):
    n, width, delta = (30, 6.0, 0.05) if seed == 0 else (50, 7.5, 0.03)
    positions = granjam.random_initial(n, width, seed=seed, packing=0.3)
    rust = granjam.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain"))
    ref = reference.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain"))
    assert_same_packing(rust, ref)
    assert_same_arches(rust, ref)
    for k in range(3):
        # Each kernel taps its own previous result: the chains must not drift apart.
        model = Model(delta=delta, scale_from=scale_from, kernel="plain")
        rust = granjam.tap(rust, gamma, model=model, seed=100 * seed + k)
        ref = reference.tap(ref, gamma, model=model, seed=100 * seed + k)
        assert_same_packing(rust, ref)
        assert_same_arches(rust, ref)


@pytest.mark.parametrize("move_order, support_loss", RULES)
def test_taps_with_each_rule_combination(move_order, support_loss):
    positions = granjam.random_initial(40, 7.0, seed=3, packing=0.3)
    rust = granjam.deposit(
        positions,
        7.0,
        seed=3,
        model=Model(delta=0.04, move_order=move_order, support_loss=support_loss, kernel="plain"),
    )
    ref = reference.deposit(
        positions,
        7.0,
        seed=3,
        model=Model(delta=0.04, move_order=move_order, support_loss=support_loss, kernel="plain"),
    )
    for k, gamma in enumerate([0.5, 1.0]):
        model = Model(delta=0.04, move_order=move_order, support_loss=support_loss, mc_loops=10, kernel="plain")
        rust = granjam.tap(rust, gamma, model=model, seed=k)
        ref = reference.tap(ref, gamma, model=model, seed=k)
        assert_same_packing(rust, ref)
        assert_same_arches(rust, ref)


def test_tap_walks_the_same_path():
    """The counts agree too, Monte Carlo acceptances included (the core's raw tap)."""
    from granjam.reference.tapping import tap_in_place

    packing = deposited(40, 6.0, 0.05, 8)
    amplitude = 1.0 + 0.7**2
    model = Model(delta=0.05, kernel="plain")
    _, _, rust_stats = _core.tap(packing.positions, packing.scene.to_dict(), amplitude, model.to_dict(), 9)
    positions = [tuple(p) for p in packing.positions.tolist()]
    supports = packing.supports.tolist()
    ref_stats = tap_in_place(positions, supports, 6.0, amplitude, model, Rng(9))
    assert ref_stats == dict(rust_stats)
    assert ref_stats["mc_accepted"] > 0 and ref_stats["mc_rejected"] > 0


def test_tap_by_amplitude_without_mc_loops_and_bad_arguments():
    packing = deposited(30, 6.0, 0.05, 5)
    for amplitude, loops in [(1.3, 20), (1.8, 0)]:
        model = Model(delta=0.05, kernel="plain", mc_loops=loops)
        assert_same_packing(
            granjam.tap(packing, amplitude=amplitude, model=model),
            reference.tap(packing, amplitude=amplitude, model=model),
        )
    bad = [
        ((packing,), {}),  # neither gamma nor amplitude
        ((packing, 0.5), {"amplitude": 1.2}),  # both
        ((packing, -0.5), {}),
        ((packing,), {"amplitude": 1.0}),
        ((packing, 0.5), {"model": "plain"}),
        ((packing.positions, 0.5), {}),
    ]
    for args, kwargs in bad:
        kwargs = {"model": Model(kernel="plain")} | kwargs
        with pytest.raises((TypeError, ValueError)) as rust_error:
            granjam.tap(*args, **kwargs)
        with pytest.raises((TypeError, ValueError)) as ref_error:
            reference.tap(*args, **kwargs)
        assert type(ref_error.value) is type(rust_error.value), (args, kwargs)
