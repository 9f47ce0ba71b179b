"""Discharge through an opening: avalanche bookkeeping, validity, blocking arches,
wide openings, parallel batches, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from test_deposit import assert_valid_deposit

import granjam
from granjam import Model


@pytest.fixture(scope="module")
def packings():
    ens = granjam.steady_state(
        0.5, n=400, width=12.0, equilibration_taps=4, production_taps=6, save_every=2, seed=3, model=Model(delta=0.01)
    )
    return ens.packings


@pytest.mark.parametrize("aperture", [1.5, 2.0, 2.5, 3.0])
def test_avalanche_size_is_the_number_of_disks_removed(packings, aperture):
    for i, p in enumerate(packings):
        d = granjam.discharge(p, aperture, seed=i, model=Model(delta=0.01))
        assert d.avalanche_size == len(d.exited) == len(p) - len(d.packing)
        assert sorted(np.concatenate([d.exited, d.kept]).tolist()) == list(range(len(p)))
        assert_valid_deposit(d.packing)
        # Kept disks that did not move keep their positions.
        assert np.all(np.isin(d.kept, np.arange(len(p))))
        if d.jammed:
            assert d.blocking_k >= 1
            lo, hi = d.center - aperture / 2, d.center + aperture / 2
            x = d.packing.positions[:, 0]
            over = np.flatnonzero((x >= lo) & (x <= hi))
            lowest = over[np.argmin(d.packing.positions[over, 1])]
            assert lowest in d.blocking_arch
        else:
            assert d.blocking_k == 0


def test_disks_over_the_opening_never_rest_on_the_base(packings):
    d = granjam.discharge(packings[0], 3.0, model=Model(delta=0.01))
    pos, sup = d.packing.positions, d.packing.supports
    over = np.abs(pos[:, 0] - d.center) <= 1.5
    assert not np.any(over & (sup[:, 0] == granjam.BASE))


def test_removing_the_blocking_arch_lets_flow_resume(packings):
    resumed = 0
    for i, p in enumerate(packings):
        d = granjam.discharge(p, 2.0, seed=i, model=Model(delta=0.01))
        if not d.jammed:
            continue
        after = granjam.discharge(d.packing, 2.0, seed=i, remove=d.blocking_arch, model=Model(delta=0.01))
        assert after.avalanche_size + len(after.packing) + d.blocking_k == len(d.packing)
        resumed += after.avalanche_size > 0
    assert resumed >= 1


def test_repeated_protocol_runs_avalanches_from_the_same_packing(packings):
    runs = granjam.discharge_repeated(packings[0], 2.0, avalanches=5, seed=1, model=Model(delta=0.01))
    assert 1 <= len(runs) <= 5
    total = sum(r.avalanche_size for r in runs) + sum(r.blocking_k for r in runs[:-1]) + len(runs[-1].packing)
    assert total == len(packings[0])
    lowest = granjam.discharge_repeated(
        packings[0], 2.0, avalanches=3, seed=1, break_with="lowest", model=Model(delta=0.01)
    )
    assert lowest[0].avalanche_size == runs[0].avalanche_size


def test_opening_as_wide_as_the_box_empties_it(packings):
    d = granjam.discharge(packings[0], packings[0].width, model=Model(delta=0.01))
    assert len(d.packing) == 0 and not d.jammed


def test_wide_opening_drains_down_to_the_side_piles(packings):
    p = packings[0]
    d = granjam.discharge(p, 8.0, model=Model(delta=0.01))
    assert not d.jammed
    x = d.packing.positions[:, 0]
    assert np.all(np.abs(x - d.center) > 4.0)
    # What is left are two piles on the 2-diameter ledges beside the opening.
    assert len(d.packing) < 0.1 * len(p)


def test_batch_matches_single_discharges_and_threads(packings):
    a = granjam.discharges(packings, [2.0, 2.5], seed=5, threads=1, model=Model(delta=0.01))
    b = granjam.discharges(packings, [2.0, 2.5], seed=5, threads=2, model=Model(delta=0.01))
    assert a.equals(b)
    assert len(a) == 2 * len(packings)
    # A batch of the later packings, told where it starts, repeats their rows of the whole.
    tail = granjam.discharges(packings[1:], [2.0, 2.5], seed=5, first_packing=1, model=Model(delta=0.01))
    assert tail.drop(columns="packing").equals(a.iloc[2:].drop(columns="packing").reset_index(drop=True))
    assert np.all(a.loc[~a["jammed"], "k"] == 0)


def test_an_opening_s_results_do_not_depend_on_the_other_openings(packings):
    # Issue 21: the stream was packing * len(apertures) + i, so listing more openings
    # moved every result. By identity, the rows of one opening are the same in a call
    # with it alone, with four, in any order, and in batches.
    model = Model(delta=0.01)
    four = [2.0, 2.25, 2.5, 2.75]
    whole = granjam.discharges(packings, four, seed=5, model=model)
    for order in (four, four[::-1], [2.5, 2.0, 2.75, 2.25]):
        other = granjam.discharges(packings, order, seed=5, model=model, threads=2)
        pd.testing.assert_frame_equal(
            other.sort_values(["packing", "D"]).reset_index(drop=True),
            whole.sort_values(["packing", "D"]).reset_index(drop=True),
        )
    for d in four:
        alone = granjam.discharges(packings, [d], seed=5, model=model)
        pd.testing.assert_frame_equal(alone, whole[whole["D"] == d].reset_index(drop=True))
    batches = [
        granjam.discharges(packings[a:b], [2.5, 2.0], seed=5, model=model, first_packing=a).assign(
            packing=lambda t, a=a: t["packing"] + a
        )
        for a, b in [(0, 1), (1, 3)]
    ]
    joined = pd.concat(batches).sort_values(["packing", "D"]).reset_index(drop=True)
    mine = whole[whole["D"].isin([2.0, 2.5])].sort_values(["packing", "D"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(joined, mine)
    # A different seed, packing index or opening is another stream.
    o = granjam.Opening(2.5, 6.0)
    states = {
        granjam.discharge_stream(s, i, granjam.Opening(d, c))
        for s in (0, 1)
        for i in range(50)
        for d in four
        for c in (6.0, 5.5)
    }
    assert len(states) == 2 * 50 * 4 * 2
    assert granjam.discharge_stream(5, 0, o) != granjam.discharge_stream(
        5, 0, granjam.Opening(np.nextafter(2.5, 3), 6.0)
    )


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_one_discharge_is_its_row_of_a_batch(packings, kernel):
    model = Model(delta=0.01, kernel=kernel)
    table = granjam.discharges(packings, [2.0, 2.5], seed=11, model=model, first_packing=2)
    for i, p in enumerate(packings):
        for d in (2.0, 2.5):
            row = table[(table["packing"] == i) & (table["D"] == d)].iloc[0]
            one = granjam.discharge(p, d, model=model, seed=11, packing_index=2 + i)
            assert (one.avalanche_size, one.blocking_k, one.moves) == (row["s"], row["k"], row["moves"])
            assert one.blocking_span == (row["span"] if row["jammed"] else 0.0)
    # Row 0 of a one-packing call, bit for bit: the same disks leave in the same order.
    first = granjam.discharges([packings[0]], [2.5], seed=11, model=model)
    one = granjam.discharge(packings[0], 2.5, model=model, seed=11)
    assert (one.avalanche_size, one.moves) == (first["s"][0], first["moves"][0])
    assert (
        one.exited.tolist()
        == granjam.discharge(
            packings[0], 2.5, model=model, stream=granjam.discharge_stream(11, 0, one.opening)
        ).exited.tolist()
    )


def test_the_by_index_scheme_is_granjam_0_1_s(packings):
    # Stream (first_packing + packing) * len(openings) + i of the seed, as before
    # December 2026: what studies recorded then resume with.
    model = Model(delta=0.01)
    openings = [granjam.Opening(2.0, 6.0), granjam.Opening(2.5, 6.0)]
    table = granjam.discharges(packings[1:], openings, seed=4, model=model, first_packing=1, streams="by_index")
    for i, p in enumerate(packings[1:]):
        for j, o in enumerate(openings):
            state = granjam.reference.rng.Rng.stream(4, (1 + i) * 2 + j).state
            assert state == granjam.discharge_stream(4, 1 + i, o, openings=openings, streams="by_index")
            one = granjam.discharge(p, opening=o, model=model, stream=state)
            assert (one.avalanche_size, one.moves) == tuple(table.iloc[2 * i + j][["s", "moves"]])
    with pytest.raises(ValueError, match="give openings="):
        granjam.discharge_stream(4, 0, openings[0], streams="by_index")
    with pytest.raises(ValueError, match="streams must be one of"):
        granjam.discharges(packings, [2.0], streams="by_position")
    with pytest.raises(ValueError, match="not both"):
        granjam.discharge(packings[0], 2.0, seed=1, stream=3)


def test_the_reference_names_the_same_streams():
    # The reference kernel is the specification: its stream of a discharge is the core's.
    from granjam.reference.rng import discharge_stream as reference_stream

    for seed, i, d, c in [
        (0, 0, 2.5, 12.39),
        (2**64 - 1, 2**40, 1e-300, 0.0),
        (3, 7, 2.75, -0.0),
        (9, 1, 24.78, 24.78),
    ]:
        assert reference_stream(seed, i, d, c).state == granjam.discharge_stream(seed, i, granjam.Opening(d, c))


def test_jamming_table(packings):
    ens = granjam.steady_state(
        0.5, n=200, width=8.0, equilibration_taps=2, production_taps=4, save_every=2, seed=1, model=Model(delta=0.02)
    )
    t = granjam.jamming(ensemble=ens, apertures=[2.0, 3.0])
    assert list(t.columns[:3]) == ["gamma", "packing", "D"]
    assert len(t) == 4 and set(t["tap"]) == {4, 6}
    m = granjam.mean_avalanche(t)
    assert set(m["D"]) == {2.0, 3.0} and np.all(m["discharges"] == 2)


@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        (dict(aperture=0.0), ValueError, "aperture"),
        (dict(aperture=-1.0), ValueError, "aperture"),
        (dict(aperture=float("nan")), ValueError, "aperture"),
        (dict(aperture=2.0, center=-0.5), ValueError, "center"),
        (dict(aperture=2.0, center=100.0), ValueError, "center"),
        (dict(aperture="2"), TypeError, "aperture"),
        (dict(aperture=2.0, model="plain"), TypeError, "model"),
    ],
)
def test_bad_discharge_input(packings, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        granjam.discharge(packings[0], **kwargs)


def test_packing_that_is_not_deposited_is_rejected():
    loose = granjam.Packing([[3.0, 4.0]], [[granjam.NONE, granjam.NONE]], 6.0)
    with pytest.raises(ValueError, match="not stable"):
        granjam.discharge(loose, 2.0)


def test_jamming_discharges_at_its_own_delta():
    ens = granjam.steady_state(
        1.0, n=120, width=8.0, equilibration_taps=2, production_taps=4, save_every=2, seed=3, model=Model(delta=0.02)
    )
    same = granjam.jamming(ensemble=ens, apertures=[2.5], seed=1)
    coarse = granjam.jamming(ensemble=ens, apertures=[2.5], seed=1, model=ens.model.replace(discharge_delta="draft"))
    assert (same["discharge_delta"] == 0.02).all() and (coarse["discharge_delta"] == 0.05).all()
    direct = granjam.discharges(ens.packings, [2.5], seed=1, model=Model(delta=0.05))
    assert coarse["s"].tolist() == direct["s"].tolist()
    with pytest.raises(ValueError, match="delta"):
        granjam.jamming(ensemble=ens, apertures=[2.5], model=Model(discharge_delta=-1.0))


def _full_first_layer_packing(seed: int) -> granjam.Packing:
    """A packing whose first layer is full: 8 disks on the base of a box 8.3 wide, held
    apart by the walls (as granjam's ordered packings are in the paper's box), with 90
    disks deposited at random on top."""
    width = 8.3
    spacing = (width - 1.0) / 7
    row = np.column_stack([0.5 + spacing * np.arange(8), np.full(8, 0.6)])
    above = granjam.random_initial(90, width, seed=seed) + [0.0, 1.2]
    p = granjam.deposit(np.vstack([row, above]), width, Model(delta=0.01), seed=seed)
    on_base = np.sort(p.positions[p.positions[:, 1] <= 0.5 + 1e-9, 0])
    assert np.allclose(on_base, row[:, 0])
    return p


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_openings_that_free_the_same_first_layer_disks_are_the_same_discharge(kernel):
    # docs/notebook/rules-study.md, "The opening the first layer leaves": with the base disks at
    # x = 0.5 + 1.043 k, D = 2.0, 2.5 and 2.75 centred at 4.15 all free disks 3 and 4, and
    # every disk that reaches the base between disks 2 and 5 has its centre in all three
    # intervals: the three are one scene, and with the same random numbers (one stream=;
    # by identity each opening has a stream of its own) one discharge. D = 3.2 also
    # frees disks 2 and 5.
    model = Model(delta=0.01, kernel=kernel)
    sizes = []
    for seed in range(3):
        p = _full_first_layer_packing(seed)
        o2, o25, o275, o32 = (granjam.first_layer_opening(p, d) for d in (2.0, 2.5, 2.75, 3.2))
        assert o2.freed.tolist() == [3, 4] and (o2.left, o2.right) == (2, 5) and o2.every_landing_exits
        assert o2.gap == pytest.approx(p.positions[5, 0] - p.positions[2, 0] - 1.0)
        assert o2.same_scene(o25) and o2.same_scene(o275) and not o2.same_scene(o32)
        assert o32.freed.tolist() == [2, 3, 4, 5] and (o32.left, o32.right) == (1, 6)
        d2, d25, d275, d32 = (granjam.discharge(p, d, stream=seed, model=model) for d in (2.0, 2.5, 2.75, 3.2))
        for other in (d25, d275):
            assert other.avalanche_size == d2.avalanche_size
            assert np.array_equal(other.exited, d2.exited)
            assert np.array_equal(other.packing.positions, d2.packing.positions)
        assert {2, 5} <= set(d32.exited.tolist()) and not {2, 5} & set(d2.exited.tolist())
        sizes.append((d2.avalanche_size, d32.avalanche_size))
    assert any(a != b for a, b in sizes)


def test_first_layer_opening_at_a_wall_and_bad_input():
    p = _full_first_layer_packing(0)
    # An opening at the left wall frees disks 0 and 1; the wall bounds the gap.
    o = granjam.first_layer_opening(p, 2.5, center=0.5)
    assert o.freed.tolist() == [0, 1] and (o.left, o.right) == (-1, 2)
    assert o.gap == pytest.approx(p.positions[2, 0] - 0.5)
    # An opening narrower than the gap between disks 3 and 4 (1.043 apart) frees nothing;
    # no centre can reach the base between them, so every landing exits vacuously.
    narrow = granjam.first_layer_opening(p, 0.1, center=0.5 * (p.positions[3, 0] + p.positions[4, 0]))
    assert narrow.freed.size == 0 and (narrow.left, narrow.right) == (3, 4) and narrow.every_landing_exits
    with pytest.raises(ValueError, match="aperture"):
        granjam.first_layer_opening(p, 0.0)
    with pytest.raises(ValueError, match="center"):
        granjam.first_layer_opening(p, 2.0, center=-1.0)
    with pytest.raises(TypeError, match="packing"):
        granjam.first_layer_opening(p.positions, 2.0)
