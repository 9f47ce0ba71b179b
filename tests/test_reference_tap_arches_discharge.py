"""The pure-Python reference kernel against the Rust core beyond a plain deposit: the
rule options of the deposition, taps, arches and discharges through an opening.

Both kernels get the same arguments and seeds and must reach the same result:
positions within 1e-9 (in practice bit for bit), identical supports, arches, exit
orders and move counts. Every reference result is also checked against the
invariants of a deposit (``Packing.check_deposited``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
import granjam  # noqa: E402
from granjam import Model, _core  # noqa: E402
from granjam.discharging import discharge as rust_discharge  # noqa: E402
from granjam.packing import BASE, NONE, RIGHT_WALL, Packing  # noqa: E402
from granjam.reference.deposition import move_cap, run_deposition  # noqa: E402
from granjam.reference.rng import MASK64, Rng  # noqa: E402

RULES = [(order, loss) for order in ("sweeps", "random") for loss in ("keep", "fall")]


def assert_same_packing(rust: Packing, ref: Packing) -> None:
    ref.check_deposited()
    assert rust.width == ref.width
    assert rust.positions.shape == ref.positions.shape
    assert np.allclose(rust.positions, ref.positions, atol=1e-9, rtol=0), np.abs(rust.positions - ref.positions).max()
    assert np.array_equal(rust.supports, ref.supports), np.flatnonzero((rust.supports != ref.supports).any(axis=1))


def assert_same_arches(rust: Packing, ref: Packing) -> None:
    a, b = granjam.arches(rust), reference.arches(ref)
    assert list(a.columns) == list(b.columns) == ["k", "span", "members", "left", "right"]
    assert len(a) == len(b)
    for col in ("k", "left", "right"):
        assert a[col].dtype == b[col].dtype, col
        assert a[col].tolist() == b[col].tolist(), col
    assert np.allclose(a["span"].to_numpy(), b["span"].to_numpy(), atol=1e-9, rtol=0)
    assert [m.tolist() for m in a["members"]] == [m.tolist() for m in b["members"]]
    assert all(m.dtype == np.int64 for m in b["members"])


def assert_same_discharge(rust, ref) -> None:
    assert_same_packing(rust.packing, ref.packing)
    assert ref.avalanche_size == rust.avalanche_size == len(ref.exited)
    assert ref.exited.tolist() == rust.exited.tolist()  # same disks, same order
    assert ref.kept.tolist() == rust.kept.tolist()
    assert ref.jammed == rust.jammed
    assert ref.blocking_arch.tolist() == rust.blocking_arch.tolist()
    assert abs(ref.blocking_span - rust.blocking_span) <= 1e-9
    assert ref.moves == rust.moves
    assert (ref.aperture, ref.center) == (rust.aperture, rust.center)


@lru_cache(maxsize=None)
def deposited(n: int, width: float, delta: float, seed: int) -> Packing:
    """A Rust deposit (checked against the reference), the common input of the
    discharges so that both kernels start from the very same packing."""
    positions = granjam.random_initial(n, width, seed=seed, packing=0.35)
    rust = granjam.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain"))
    assert_same_packing(rust, reference.deposit(positions, width, seed=seed, model=Model(delta=delta, kernel="plain")))
    return rust


# ---------------------------------------------------------------------------
# Deposition: every rule combination
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("move_order, support_loss", RULES)
@pytest.mark.parametrize("n, width, seed", [(12, 6.0, 0), (25, 8.0, 1), (40, 6.0, 2), (40, 8.0, 2**64 - 1)])
def test_deposit_with_each_rule_combination(move_order, support_loss, n, width, seed):
    positions = granjam.random_initial(n, width, seed=seed % 1000, packing=0.3)
    model = Model(delta=0.02, kernel="plain", move_order=move_order, support_loss=support_loss)
    rust, rust_stats = granjam.deposit(positions, width, model, seed, stats=True)
    ref, ref_stats = reference.deposit(positions, width, model, seed, stats=True)
    assert_same_packing(rust, ref)
    assert ref_stats == rust_stats  # the same moves, in the same order
    if move_order == "random":
        assert ref_stats["sweeps"] == 0


_SCENES = {
    # Symmetric scenes: exact ties, coin flips, wall contacts, supports lost in chains.
    "exactly above": ([[5.0, 0.5], [5.0, 3.0], [5.0, 4.0], [4.4, 6.0]], 10.0),
    "column one diameter wide": ([[0.5, 0.5 + 1.5 * k] for k in range(6)], 1.0),
    "narrow box": ([[0.5 + 0.3 * (k % 2), 0.5 + 1.2 * k] for k in range(10)], 1.9),
    "tower": ([[3.0 + 0.01 * k, 0.5 + 1.1 * k] for k in range(8)], 6.0),
}


@pytest.mark.parametrize("move_order, support_loss", RULES)
@pytest.mark.parametrize("scene", sorted(_SCENES))
def test_hand_built_scenes_with_each_rule_combination(scene, move_order, support_loss):
    positions, width = _SCENES[scene]
    for seed in (0, 7):
        model = Model(delta=0.05, kernel="plain", move_order=move_order, support_loss=support_loss)
        rust, rust_stats = granjam.deposit(positions, width, model, seed, stats=True)
        ref, ref_stats = reference.deposit(positions, width, model, seed, stats=True)
        assert_same_packing(rust, ref)
        assert ref_stats == rust_stats


@pytest.mark.parametrize("seed", range(16))
def test_disk_balanced_on_pivot_between_touching_neighbours_settles(seed):
    """The reference side of the Rust regression test of the same name: a disk exactly
    above its pivot, touching a neighbour below on one side and one above on the
    other, is held by whichever the coin sends it into (the pivot counts as behind
    it), in at most two moves."""
    top = (5.0, 1.5)

    def polar(deg):
        return (top[0] + math.cos(math.radians(deg)), top[1] + math.sin(math.radians(deg)))

    positions = [(5.0, 0.5), top, polar(-20.0), polar(170.0)]
    # The neighbours are pinned (marked stable) so only the balanced disk moves.
    supports = [[BASE, NONE], [0, NONE], [BASE, NONE], [BASE, NONE]]
    stats = run_deposition(positions, supports, 10.0, 0.0062, Rng(seed), Model(kernel="plain"))
    assert stats["moves"] <= 2, stats
    assert positions[1] == top
    assert supports[1][0] == 0 and supports[1][1] in (2, 3), supports[1]


def test_move_cap_saturates():
    assert move_cap(10.0, 0.01) == (math.ceil(10.0 / 0.01) + math.ceil(2 * math.pi / 0.01) + 100) * 50
    assert move_cap(10.0, 1e-300) == MASK64  # the cast saturates
    assert move_cap(0.5, 5e-324) == MASK64  # infinite steps
    assert 0.5 / 2.0**-61 + 2 * math.pi / 2.0**-61 < 2.0**64  # the steps fit in a u64 ...
    assert move_cap(0.5, 2.0**-61) == MASK64  # ... 50 times them does not
    assert move_cap(7.0, 0.1, max_moves_per_disk=3) == 3


@pytest.mark.parametrize("model", [Model(delta=0.1), {"delta": 0.1}, 0.1])
def test_deposit_rejects_what_the_core_rejects(model):
    # Unknown rule names are the Model's to refuse (tests/test_model.py); the reference
    # refuses a model for another kernel, and both refuse what is not a Model.
    for kernel in (granjam.deposit, reference.deposit):
        if kernel is granjam.deposit and isinstance(model, Model):
            continue
        with pytest.raises((TypeError, ValueError)) as error:
            kernel([[2.0, 3.0]], 5.0, model, 0)
        assert type(error.value) is (ValueError if isinstance(model, Model) else TypeError)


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


# ---------------------------------------------------------------------------
# Arches of hand-built packings
# ---------------------------------------------------------------------------


def test_arches_of_hand_built_packings():
    h = 0.5 + math.sqrt(0.19)
    two = Packing([[1.0, 0.5], [1.9, h], [2.9, h], [3.8, 0.5]], [[BASE, NONE], [0, 2], [3, 1], [BASE, NONE]], 5.0)
    # A disk held between a disk and the right wall pairs with nothing on that side.
    wall = Packing([[1.8, 0.5], [2.5, 0.5 + math.sqrt(0.51)]], [[BASE, NONE], [0, RIGHT_WALL]], 3.0)
    empty = Packing(np.empty((0, 2)), np.empty((0, 2), dtype=np.int64), 3.0)
    for packing in (two, wall, empty):
        assert_same_arches(packing, packing)
    table = reference.arches(two)
    assert table["members"][0].tolist() == [1, 2] and table["k"].tolist() == [2]
    assert abs(table["span"][0] - 1.0) < 1e-12
    assert len(reference.arches(wall)) == 0 and len(reference.arches(empty)) == 0
    with pytest.raises(TypeError):
        reference.arches(two.positions)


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


def test_the_reference_deposit_function_does_not_shadow_its_module():
    import importlib

    module = importlib.import_module("granjam.reference.deposition")
    assert reference.deposit is module.deposit and callable(reference.deposit)
    assert reference.tap.__module__ == "granjam.reference.tapping"
    assert reference.discharge.__module__ == "granjam.reference.discharging"
