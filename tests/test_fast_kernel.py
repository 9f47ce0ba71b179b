"""The fast kernel against the plain one: valid packings, and the same statistics.

The full comparison (200 packings of N = 1500 per Γ) is `lab/kernel_equivalence.py`,
reported in `docs/notebook/performance.md`, and at Γ = 1.0 the validation
`tests/test_kernel_equivalence.py` (`pytest -m validation`); this is the same test at a
small scale.
"""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model

SMALL = dict(n=150, width=10.0, equilibration_taps=20, production_taps=60, save_every=2, replicas=4, seed=5)


def block_means(ens: granjam.Ensemble, column: str, block: int = 5) -> np.ndarray:
    return granjam.block_means(ens.saved.merge(ens.series, on=["replica", "tap"]), column, block)


def z_score(a: np.ndarray, b: np.ndarray) -> float:
    sem = np.hypot(a.std(ddof=1) / np.sqrt(len(a)), b.std(ddof=1) / np.sqrt(len(b)))
    return float((a.mean() - b.mean()) / sem)


def both_kernels(sizes=None) -> dict[tuple[str, float], granjam.Ensemble]:
    """SMALL's ensembles of both kernels at Γ = 1.0 and 0.5, of the disks ``sizes`` gives."""
    return {
        (kernel, gamma): granjam.steady_state(gamma, **SMALL, sizes=sizes, model=Model(delta=0.02, kernel=kernel))
        for kernel in ("plain", "fast")
        for gamma in (1.0, 0.5)
    }


@pytest.fixture(scope="module")
def ensembles() -> dict[tuple[str, float], granjam.Ensemble]:
    return both_kernels()


@pytest.mark.parametrize("gamma", [1.0, 0.5])
@pytest.mark.parametrize("column", ["phi", "arches_per_particle", "mean_arch_size"])
def test_fast_and_plain_kernels_agree_at_small_scale(ensembles, column, gamma):
    z = z_score(block_means(ensembles["plain", gamma], column), block_means(ensembles["fast", gamma], column))
    assert abs(z) < 3.0, f"{column} at gamma {gamma}: fast and plain differ by {z:.1f} standard errors"


def test_the_comparison_can_tell_two_tap_intensities_apart(ensembles):
    # The same statistic separates Γ = 0.5 from Γ = 1.0 (z = 12 and 14 when written),
    # far beyond the bound above: the agreement is not for lack of power.
    for kernel in ("plain", "fast"):
        z = z_score(block_means(ensembles[kernel, 0.5], "phi"), block_means(ensembles[kernel, 1.0], "phi"))
        assert abs(z) > 6.0, f"{kernel}: z = {z:.1f}"


def test_fast_kernel_does_fewer_moves_for_the_same_falls(ensembles):
    for gamma in (1.0, 0.5):
        plain = ensembles["plain", gamma].series["moves"].sum()
        fast = ensembles["fast", gamma].series["moves"].sum()
        assert fast < plain / 2, (gamma, fast, plain)


def test_fast_kernel_packings_are_valid_deposits(ensembles):
    for gamma in (1.0, 0.5):
        for p in ensembles["fast", gamma].packings[::10]:
            p.check_deposited()


def test_fast_discharges_leave_valid_packings_and_agree_with_plain(ensembles):
    packings = ensembles["fast", 1.0].packings
    tables = {
        k: granjam.discharges(packings, [2.5], seed=3, model=Model(delta=0.02, kernel=k)) for k in ("plain", "fast")
    }
    n = SMALL["n"]
    for t in tables.values():
        # An opening frees at least the disk above it, and the side piles stay; a jam rests
        # on an arch of two disks or more (one cannot span 2.5 diameters), a flow that
        # did not jam on none.
        assert t["s"].between(1, n - 1).all(), t["s"].describe()
        assert (t.loc[t["jammed"], "k"] >= 2).all() and (t.loc[~t["jammed"], "k"] == 0).all()
    s_plain, s_fast = tables["plain"]["s"].to_numpy(), tables["fast"]["s"].to_numpy()
    assert abs(z_score(s_plain.astype(float), s_fast.astype(float))) < 3.0
    r = granjam.discharge(packings[0], 2.5, seed=1, model=Model(delta=0.02, kernel="fast"))
    r.packing.check_deposited()
    assert r.avalanche_size == len(r.exited)


def test_fast_kernel_is_reproducible_across_threads():
    kwargs = dict(SMALL, replicas=3, production_taps=10, save_every=5, model=Model(delta=0.02, kernel="fast"))
    a = granjam.steady_state(1.0, threads=1, **kwargs)
    b = granjam.steady_state(1.0, threads=2, **kwargs)
    for p, q in zip(a.packings, b.packings):
        np.testing.assert_array_equal(p.positions, q.positions)
        np.testing.assert_array_equal(p.supports, q.supports)


def test_bad_kernel_names_and_combinations_are_value_errors():
    pos = granjam.random_initial(10, 5.0, seed=1)
    with pytest.raises(ValueError, match="kernel"):
        granjam.deposit(pos, 5.0, model=Model(kernel="turbo"))
    with pytest.raises(TypeError, match="kernel"):
        granjam.deposit(pos, 5.0, model=Model(kernel=1))
    with pytest.raises(ValueError, match="sweeps"):
        granjam.deposit(pos, 5.0, model=Model(kernel="fast", move_order="random"))
    # The default kernel is the fast one, so the random move order must name the plain one.
    with pytest.raises(ValueError, match="kernel='plain'"):
        Model(move_order="random")
    granjam.deposit(pos, 5.0, model=Model(kernel="plain", move_order="random")).check_deposited()


def test_accuracy_levels_pick_delta_everywhere():
    assert granjam.delta_for("paper") == 0.0062
    assert list(granjam.ACCURACY_LEVELS.values()) == sorted(granjam.ACCURACY_LEVELS.values(), reverse=True)
    pos = granjam.random_initial(40, 6.0, seed=2)
    a = granjam.deposit(pos, 6.0, seed=1, model=Model(delta="draft"))
    b = granjam.deposit(pos, 6.0, seed=1, model=Model(delta=granjam.delta_for("draft")))
    assert a == b
    ens = granjam.steady_state(
        1.0, n=40, width=6.0, equilibration_taps=1, production_taps=2, save_every=1, model=Model(delta="standard")
    )
    assert ens.model.delta == 0.02
    with pytest.raises(ValueError, match="draft"):
        granjam.deposit(pos, 6.0, model=Model(delta="quick"))
    with pytest.raises(ValueError, match="accuracy"):
        granjam.delta_for("quick")
    with pytest.raises(TypeError):
        granjam.delta_for(0.1)


VARIANTS = [
    dict(roll_arc="contact"),
    dict(mc_step="axes", mc_order="shuffled"),
    dict(mc_step="area", support_loss="fall"),
]


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: ",".join(f"{k}={x}" for k, x in v.items()))
def test_fast_and_plain_kernels_agree_under_the_new_rule_variants(variant):
    # The same block-mean comparison as above, at one tap intensity, for the rules added
    # for the rule study: the fast kernel's guard gap scales with the longest move
    # (a contact-arc roll turns the centre by 2 delta), so its invariant holds there too.
    kw = dict(SMALL, replicas=2, production_taps=40)
    runs = {k: granjam.steady_state(0.7, **kw, model=Model(delta=0.02, kernel=k, **variant)) for k in ("plain", "fast")}
    for column in ("phi", "arches_per_particle"):
        z = z_score(block_means(runs["plain"], column), block_means(runs["fast"], column))
        assert abs(z) < 3.5, f"{column} under {variant}: fast and plain differ by {z:.1f} standard errors"
    for p in runs["fast"].packings[::5]:
        p.check_deposited()


# -- disks of several sizes -------------------------------------------------------------


@pytest.fixture(scope="module")
def bidisperse() -> dict[tuple[str, float], granjam.Ensemble]:
    return both_kernels(granjam.Bidisperse(1.4))


@pytest.mark.parametrize("gamma", [1.0, 0.5])
@pytest.mark.parametrize("column", ["phi", "arches_per_particle", "mean_arch_size"])
def test_fast_and_plain_kernels_agree_on_a_bidisperse_mixture(bidisperse, column, gamma):
    # The comparison above on a mixture of ratio 1.4, half large (the full one at N = 1500:
    # docs/notebook/performance.md, "The fast kernel with disks of several sizes").
    z = z_score(block_means(bidisperse["plain", gamma], column), block_means(bidisperse["fast", gamma], column))
    assert abs(z) < 3.0, f"{column} at gamma {gamma}: fast and plain differ by {z:.1f} standard errors"


def test_the_bidisperse_comparison_can_tell_two_tap_intensities_apart(bidisperse):
    for kernel in ("plain", "fast"):
        z = z_score(block_means(bidisperse[kernel, 0.5], "phi"), block_means(bidisperse[kernel, 1.0], "phi"))
        assert abs(z) > 6.0, f"{kernel}: z = {z:.1f}"


def test_fast_kernel_bidisperse_packings_are_valid_and_keep_their_radii(bidisperse):
    diameters = granjam.Bidisperse(1.4).diameters(SMALL["n"])
    for gamma in (1.0, 0.5):
        for p in bidisperse["fast", gamma].packings[::5]:
            p.check_deposited()
            assert np.array_equal(2 * p.radii, diameters)
    # It skips the free falls: far fewer moves for the same taps.
    plain = bidisperse["plain", 1.0].series["moves"].sum()
    assert bidisperse["fast", 1.0].series["moves"].sum() < plain / 2
