"""The pure-Python reference kernel (``granjam.reference``): its random stream, its
geometry and analytic deposits, and — the point of it — configuration-for-configuration
agreement with the Rust kernel (``granjam.deposit``) for the same inputs and seed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granjam import Model

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from granjam.packing import BASE, LEFT_WALL, NONE, RIGHT_WALL  # noqa: E402
from granjam.reference import Rng, geometry  # noqa: E402
from granjam.reference.geometry import Hit, Roll, fall_to_contact, roll_to_contact, wrap  # noqa: E402

try:
    from granjam import deposit as rust_deposit
    from granjam import random_initial
except ImportError as exc:  # the bindings are not built (yet)
    rust_deposit = random_initial = None
    _RUST_MISSING = (
        f"granjam.deposit / granjam.random_initial are not importable ({exc}); build with `pip install -e .`"
    )
else:
    _RUST_MISSING = ""

requires_rust = pytest.mark.skipif(rust_deposit is None, reason=_RUST_MISSING or "n/a")


# ---------------------------------------------------------------------------
# The random stream
# ---------------------------------------------------------------------------


def test_splitmix64_reference_values():
    # First outputs of SplitMix64 from state 0 (Vigna's reference C code).
    rng = Rng(0)
    assert rng.next_u64() == 0xE220A8397B1DCDAF
    assert rng.next_u64() == 0x6E789E6AA1B965F4
    assert rng.next_u64() == 0x06C45D188009454F


def test_derived_draws_are_built_from_one_next_u64():
    x = Rng(7).next_u64()
    assert Rng(7).uniform() == (x >> 11) / 2.0**53
    assert Rng(7).below(10) == (x * 10) >> 64
    assert Rng(7).coin() == bool(x >> 63)
    rng = Rng(7)
    for _ in range(10_000):
        assert 0.0 <= rng.uniform() < 1.0
        assert 0 <= rng.below(3) < 3


def test_shuffle_is_fisher_yates_from_the_top():
    items = list(range(6))
    Rng(3).shuffle(items)
    expected = list(range(6))
    draws = Rng(3)
    for i in range(5, 0, -1):
        j = draws.below(i + 1)
        expected[i], expected[j] = expected[j], expected[i]
    assert items == expected
    assert sorted(items) == list(range(6))
    one = [42]
    rng = Rng(3)
    rng.shuffle(one)
    assert one == [42] and rng == Rng(3)  # nothing to shuffle, nothing drawn


def test_streams_differ_and_wrap_to_64_bits():
    assert Rng.stream(1, 0).next_u64() != Rng.stream(1, 1).next_u64()
    rng = Rng(2**64 - 1)
    rng.next_u64()
    assert 0 <= rng.state < 2**64
    Rng.stream(0, 2**64 - 1)  # stream + 1 wraps to 0, as wrapping_add does


@pytest.mark.parametrize("seed, error", [(-1, ValueError), (2**64, ValueError), (1.0, TypeError), ("1", TypeError)])
def test_rng_rejects_bad_seeds(seed, error):
    with pytest.raises(error):
        Rng(seed)


# ---------------------------------------------------------------------------
# Geometry (the same cases as rust/geometry/*.rs)
# ---------------------------------------------------------------------------


def test_fall_lands_on_base_and_respects_max_travel():
    assert fall_to_contact((3.0, 2.0), 10.0, []) == Hit(1.5, BASE)
    assert fall_to_contact((3.0, 2.0), 1.0, []) is None


def test_fall_lands_on_disk_at_exact_contact_height_without_tunnelling():
    hit = fall_to_contact((1.6, 5.0), 100.0, [(0, (1.0, 0.5))])
    assert hit.obstacle == 0
    assert abs(5.0 - hit.travel - 1.3) < 1e-15
    assert fall_to_contact((0.0, 50.0), 1e6, [(4, (0.3, 10.0))]).obstacle == 4


def test_fall_grazes_a_level_neighbour_and_hits_an_overlap_at_zero():
    assert fall_to_contact((2.0, 3.0), 0.1, [(1, (1.0, 3.0))]) is None
    assert fall_to_contact((0.6, 1.0 + 0.8 - 1e-16), 0.1, [(2, (0.0, 1.0))]) == Hit(0.0, 2)


def test_exact_tie_goes_to_lower_index_whatever_the_order():
    p = (0.6, 3.0)
    a = fall_to_contact(p, 10.0, [(5, (0.0, 0.5)), (3, (1.2, 0.5))])
    b = fall_to_contact(p, 10.0, [(3, (1.2, 0.5)), (5, (0.0, 0.5))])
    assert a == b and a.obstacle == 3
    # Base, walls, the fixed obstacles by index (codes -5, -6, ...), the wall segments by
    # index (codes -2**33, -2**33 - 1, ...), then the disks.
    codes = (BASE, LEFT_WALL, RIGHT_WALL, -5, -6, -(2**33), -(2**33) - 1, 0, 7)
    ranks = [0, 1, 2, 3, 4, 3 + 2**32, 4 + 2**32, 3 + 2**33, 10 + 2**33]
    assert [geometry.rank(s) for s in codes] == ranks


def _roll_from(pivot, p, delta):
    direction = -1.0 if p[0] > pivot[0] else 1.0
    return Roll.start(pivot, p, direction, delta)


def test_free_roll_stops_at_the_horizontal():
    pivot = (5.0, 0.5)
    r = _roll_from(pivot, (5.6, 1.3), 10.0)
    assert r.reaches_horizontal()
    assert roll_to_contact(r, 20.0, []) is None
    assert r.horizontal_position() == (6.0, 0.5)


def test_roll_hits_a_neighbour_at_exact_distance():
    pivot, k = (5.0, 0.5), (6.2, 0.5)
    r = _roll_from(pivot, (5.0 + 0.1, 0.5 + math.sqrt(0.995)), 3.0)
    hit = roll_to_contact(r, 20.0, [(1, k)])
    assert hit.obstacle == 1
    x, y = r.position(hit.travel)
    assert abs(math.dist((x, y), k) - 1.0) < 1e-14
    assert abs(x - 5.6) < 1e-14 and abs(y - 1.3) < 1e-14


def test_roll_touching_a_neighbour_stops_only_when_moving_into_it():
    pivot = (5.0, 0.5)
    p = (5.0 + 0.2, 0.5 + math.sqrt(1.0 - 0.04))
    away = (p[0] - 0.8, p[1] + 0.6)
    assert roll_to_contact(_roll_from(pivot, p, 0.1), 20.0, [(1, away)]) is None
    into = (p[0] + 0.8, p[1] + (-0.6 + 1e-16))
    assert roll_to_contact(_roll_from(pivot, p, 0.1), 20.0, [(1, into)]).travel == 0.0


def test_roll_meets_the_wall_ahead():
    width, pivot = 3.0, (1.7, 0.5)
    r = _roll_from(pivot, (2.0, 0.5 + math.sqrt(1.0 - 0.09)), 2.0)
    hit = roll_to_contact(r, width, [])
    assert hit.obstacle == RIGHT_WALL
    assert abs(r.position(hit.travel)[0] - 2.5) < 1e-14


def test_wrap_is_fmod_based():
    assert wrap(3.5 * math.pi) == pytest.approx(-0.5 * math.pi)
    assert wrap(-3.5 * math.pi) == pytest.approx(0.5 * math.pi)
    assert wrap(math.pi) == math.pi
    assert wrap(-math.pi) == math.pi
    assert wrap(-0.25) == -0.25  # Python's % would give 2π - 0.25 before wrapping


# ---------------------------------------------------------------------------
# Analytic deposits with the reference kernel
# ---------------------------------------------------------------------------


def test_single_disk_lands_on_the_base():
    p = reference.deposit([[2.0, 7.3]], 5.0, seed=0, model=Model(delta=0.0062, kernel="plain"))
    p.check_deposited()
    assert p.positions.tolist() == [[2.0, 0.5]]
    assert p.supports.tolist() == [[BASE, NONE]]


def test_disk_dropped_off_centre_rolls_off_and_lands_beside():
    p = reference.deposit([[5.0, 0.5], [5.3, 4.0]], 10.0, seed=0, model=Model(delta=0.0062, kernel="plain"))
    p.check_deposited()
    assert p.supports[1].tolist() == [BASE, NONE]
    assert abs(p.positions[1, 1] - 0.5) < 1e-12
    assert abs(np.linalg.norm(p.positions[1] - p.positions[0]) - 1.0) < 1e-9
    assert p.positions[1, 0] > p.positions[0, 0]


@pytest.mark.parametrize("x", [1.6, 1.55, 1.7])
def test_disk_between_two_base_disks_rests_at_1_3(x):
    p = reference.deposit([[1.0, 0.5], [2.2, 0.5], [x, 3.0]], 5.0, seed=3, model=Model(delta=0.0062, kernel="plain"))
    p.check_deposited()
    assert abs(p.positions[2, 0] - 1.6) < 1e-9
    assert abs(p.positions[2, 1] - 1.3) < 1e-9
    assert sorted(p.supports[2].tolist()) == [0, 1]


def test_disk_rolling_towards_a_wall_stops_against_it():
    p = reference.deposit([[1.8, 0.5], [1.9, 3.0]], 3.0, seed=0, model=Model(delta=0.0062, kernel="plain"))
    p.check_deposited()
    assert p.supports[1].tolist() == [0, RIGHT_WALL]
    assert p.positions[1, 0] == 2.5
    assert abs(p.positions[1, 1] - (0.5 + math.sqrt(1.0 - 0.49))) < 1e-12


@pytest.mark.parametrize("seed", range(8))
def test_disk_exactly_above_its_support_falls_off_one_side(seed):
    p = reference.deposit([[5.0, 0.5], [5.0, 3.0]], 10.0, seed=seed, model=Model(delta=0.0062, kernel="plain"))
    p.check_deposited()
    assert p.supports[1].tolist() == [BASE, NONE]
    assert abs(p.positions[1, 0] - 5.0) > 0.999


def test_column_one_diameter_wide_stacks():
    positions = [[0.5, 0.5 + 1.5 * k] for k in range(6)]
    p = reference.deposit(positions, 1.0, seed=1, model=Model(delta=0.05, kernel="plain"))
    p.check_deposited()
    assert np.allclose(np.sort(p.positions[:, 1]), 0.5 + np.arange(6), atol=1e-9, rtol=0)


def test_move_cap_names_the_stuck_disk():
    with pytest.raises(reference.DepositionStuckError, match=r"disk 0 made 101 moves \(cap 100\)"):
        reference.deposit([[2.0, 40.0]], 5.0, seed=0, max_moves_per_disk=100, model=Model(delta=0.01, kernel="plain"))


def test_stats_count_the_moves():
    p, stats = reference.deposit([[2.0, 2.5]], 5.0, seed=0, stats=True, model=Model(delta=0.5, kernel="plain"))
    assert p.positions.tolist() == [[2.0, 0.5]]
    # Falls of 0.5 to y = 2.0, 1.5, 1.0, 0.5 (the last one meets the base), one per sweep.
    assert stats == {
        "moves": 4,
        "falls": 4,
        "lazy_falls": 0,
        "long_falls": 0,
        "rolls": 0,
        "zero_moves": 0,
        "sweeps": 4,
        "max_moves_of_a_disk": 4,
    }


def test_no_disks():
    p = reference.deposit(np.empty((0, 2)), 5.0, model=Model(kernel="plain"))
    assert len(p) == 0 and p.supports.shape == (0, 2)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"seed": -1}, ValueError),
        ({"seed": 2**64}, ValueError),
        ({"seed": 1.5}, TypeError),
        ({"seed": "0"}, TypeError),
        ({"model": Model(delta=0.1)}, ValueError),  # the fast kernel: the reference runs only the plain one
        ({"model": 0.1}, TypeError),
        ({"width": 0.5}, ValueError),
        ({"positions": [[1.0, 1.0], [1.5, 1.0]]}, ValueError),  # overlap
        ({"positions": [[4.6, 1.0]]}, ValueError),  # outside the box
        ({"positions": [[1.0, 0.4]]}, ValueError),  # below the base
        ({"positions": [[1.0, math.nan]]}, ValueError),
        ({"positions": [1.0, 2.0, 3.0]}, ValueError),  # not (N, 2)
        ({"max_moves_per_disk": 1.5}, TypeError),
    ],
)
def test_rejects_bad_arguments(kwargs, error):
    args = {"positions": [[2.0, 3.0]], "width": 5.0, "model": Model(delta=0.1, kernel="plain"), "seed": 0} | kwargs
    positions, width = args.pop("positions"), args.pop("width")
    with pytest.raises(error):
        reference.deposit(positions, width, **args)


# ---------------------------------------------------------------------------
# The Rust kernel against the reference
# ---------------------------------------------------------------------------


def _assert_same(rust, ref):
    ref.check_deposited()
    assert rust.width == ref.width
    assert np.allclose(rust.positions, ref.positions, atol=1e-9, rtol=0), np.abs(rust.positions - ref.positions).max()
    assert np.array_equal(rust.supports, ref.supports), np.flatnonzero((rust.supports != ref.supports).any(axis=1))


@requires_rust
@pytest.mark.parametrize("n", [1, 5, 12, 25, 40])
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_rust_and_reference_deposit_the_same_packing(n, seed):
    width = 6.0 if seed % 2 == 0 else 8.0
    positions = random_initial(n, width, seed=seed, packing=0.3)
    rust = rust_deposit(positions, width, seed=seed, model=Model(delta=0.02, kernel="plain"))
    ref = reference.deposit(positions, width, seed=seed, model=Model(delta=0.02, kernel="plain"))
    _assert_same(rust, ref)


@requires_rust
@pytest.mark.parametrize("delta, seed", [(0.05, 11), (0.02, 2**64 - 1), (0.0062, 5)])
def test_rust_and_reference_walk_the_same_path(delta, seed):
    """Also the move counts agree: the two kernels make the same moves in the same order."""
    positions = random_initial(30, 7.3, seed=seed % 1000, packing=0.35)
    rust, rust_stats = rust_deposit(positions, 7.3, seed=seed, stats=True, model=Model(delta=delta, kernel="plain"))
    ref, ref_stats = reference.deposit(positions, 7.3, seed=seed, stats=True, model=Model(delta=delta, kernel="plain"))
    _assert_same(rust, ref)
    assert rust_stats == ref_stats


# Random placements (n, width, packing, placement seed, deposition seed) whose deposit
# has a rolling disk meet a contact just as it comes level with its pivot (the
# `held_from_below` rule of `second_contact`); before that rule they ended with a
# disk resting on a level first support.
_LEVEL_PIVOT_CASES = [
    (11, 6.0, 0.07871797174919405, 356849396, 3507362050356849396),
    (13, 10.720558843006396, 0.10405986078674742, 105267608, 320874545105267608),
    (19, 4.7, 0.13131567150273496, 547175086, 5040632640547175086),
]


@requires_rust
@pytest.mark.parametrize("n, width, packing, placement_seed, seed", _LEVEL_PIVOT_CASES)
def test_rust_and_reference_agree_when_a_disk_comes_level_with_its_pivot(n, width, packing, placement_seed, seed):
    positions = random_initial(n, width, seed=placement_seed, packing=packing)
    rust, rust_stats = rust_deposit(positions, width, seed=seed, stats=True, model=Model(delta=0.0062, kernel="plain"))
    ref, ref_stats = reference.deposit(
        positions, width, seed=seed, stats=True, model=Model(delta=0.0062, kernel="plain")
    )
    _assert_same(rust, ref)
    assert rust_stats == ref_stats


@requires_rust
@pytest.mark.parametrize("n, width", [(100, 10.0), (60, 3.0)])
def test_rust_and_reference_agree_at_the_paper_step(n, width):
    """The paper's δ = 0.0062, in an open box and in a narrow one (many wall contacts)."""
    positions = random_initial(n, width, seed=n, packing=0.35)
    rust, rust_stats = rust_deposit(positions, width, seed=n, stats=True, model=Model(delta=0.0062, kernel="plain"))
    ref, ref_stats = reference.deposit(positions, width, seed=n, stats=True, model=Model(delta=0.0062, kernel="plain"))
    _assert_same(rust, ref)
    assert rust_stats == ref_stats


_SCENES = {
    # Symmetric scenes: exact ties and coin flips (a disk exactly above its support).
    "between two base disks": ([[1.0, 0.5], [2.2, 0.5], [1.6, 3.0]], 5.0),
    "exactly above": ([[5.0, 0.5], [5.0, 3.0], [5.0, 4.0], [4.4, 6.0]], 10.0),
    "against the wall": ([[1.8, 0.5], [1.9, 3.0]], 3.0),
    "column one diameter wide": ([[0.5, 0.5 + 1.5 * k] for k in range(6)], 1.0),
    "narrow box": ([[0.5 + 0.3 * (k % 2), 0.5 + 1.2 * k] for k in range(10)], 1.9),
}


@requires_rust
@pytest.mark.parametrize("scene", sorted(_SCENES))
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_rust_and_reference_agree_on_hand_built_scenes(scene, seed):
    positions, width = _SCENES[scene]
    rust, rust_stats = rust_deposit(positions, width, seed=seed, stats=True, model=Model(delta=0.05, kernel="plain"))
    ref, ref_stats = reference.deposit(positions, width, seed=seed, stats=True, model=Model(delta=0.05, kernel="plain"))
    _assert_same(rust, ref)
    assert rust_stats == ref_stats


@requires_rust
def test_rust_and_reference_agree_on_the_move_cap():
    with pytest.raises(reference.DepositionStuckError) as ref_error:
        reference.deposit([[2.0, 40.0]], 5.0, seed=0, max_moves_per_disk=100, model=Model(delta=0.01, kernel="plain"))
    with pytest.raises(Exception) as rust_error:
        rust_deposit([[2.0, 40.0]], 5.0, seed=0, max_moves_per_disk=100, model=Model(delta=0.01, kernel="plain"))
    assert type(ref_error.value) is type(rust_error.value)
    assert "disk 0 made 101 moves (cap 100)" in str(rust_error.value)


def test_the_reference_deposit_function_does_not_shadow_its_module():
    import importlib

    module = importlib.import_module("granjam.reference.deposition")
    assert reference.deposit is module.deposit and callable(reference.deposit)
    assert reference.tap.__module__ == "granjam.reference.tapping"
    assert reference.discharge.__module__ == "granjam.reference.discharging"
