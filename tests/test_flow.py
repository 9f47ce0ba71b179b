"""Sequences of avalanches (granjam.flow, issue 32): the first avalanche is a discharge,
discharge_repeated is a flow, recirculation keeps N, every avalanche ends in a valid
packing and a blocking arch, every unjam leaves a valid packing, bad arguments are
refused by name, and a flow is the same on any number of threads."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import Model, Opening, flowing
from granjam.reference.rng import Rng

MODEL = Model(delta=0.02)
UNJAMS = ("remove", "blast", "tap")


@pytest.fixture(scope="module")
def silo() -> granjam.Packing:
    p = granjam.deposit(granjam.random_initial(180, 8.0, seed=1), 8.0, MODEL, seed=1)
    return granjam.tap(p, gamma=0.6, model=MODEL, seed=2)


@pytest.fixture(scope="module")
def flows(silo) -> dict[str, granjam.Flow]:
    return {u: granjam.flow(silo, 3.0, unjam=u, avalanches=12, model=MODEL, seed=5) for u in UNJAMS}


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_the_first_avalanche_is_the_discharge(silo, kernel):
    model = MODEL.replace(kernel=kernel)
    d = granjam.discharge(silo, opening=Opening(3.0), model=model, seed=7)
    for unjam in UNJAMS:
        f = granjam.flow(silo, Opening(3.0), unjam=unjam, avalanches=2, model=model, seed=7)
        first = f.avalanches.iloc[0]
        assert (first["s"], first["moves"], first["k"]) == (d.avalanche_size, d.moves, d.blocking_k)
        assert first["span"] == d.blocking_span
        assert np.array_equal(first["members"], d.kept[d.blocking_arch])
        # The labels of the first avalanche are the input's indices.
        out = f.exits[f.exits["avalanche"] == 0]
        assert np.array_equal(out["disk"].to_numpy(), d.exited)
        assert np.array_equal(out["x"].to_numpy(), d.exit_positions[:, 0])
        assert out["sweep"].is_monotonic_increasing and out["sweep"].iloc[-1] <= first["sweeps"]
        assert first["time"] == first["sweeps"] * model.discharge_step


def test_discharge_repeated_is_the_flow_it_always_was(silo):
    # The loop granjam.discharge_repeated ran before it was a flow.
    for break_with in ("arch", "lowest"):
        before, current, remove = [], silo, ()
        for i in range(4):
            r = granjam.discharge(current, 2.5, model=MODEL, seed=3 + i, remove=remove)
            before.append(r)
            if not r.jammed:
                break
            arch = r.blocking_arch
            if break_with == "lowest":
                arch = arch[[int(np.argmin(r.packing.positions[arch, 1]))]]
            current, remove = r.packing, arch
        now = granjam.discharge_repeated(silo, 2.5, 4, model=MODEL, seed=3, break_with=break_with)
        assert len(now) == len(before)
        for a, b in zip(now, before):
            assert (a.avalanche_size, a.moves) == (b.avalanche_size, b.moves)
            assert np.array_equal(a.exited, b.exited) and np.array_equal(a.blocking_arch, b.blocking_arch)
            assert a.packing == b.packing
    assert granjam.discharge_repeated(silo, 2.5, 0, model=MODEL) == []


@pytest.mark.parametrize("unjam", UNJAMS)
def test_recirculation_keeps_every_disk(silo, flows, unjam):
    f = flows[unjam]
    t = f.avalanches
    n = len(silo)
    assert len(t) == 12 and f.stopped == "avalanches"
    # Every jam holds N disks: each avalanche starts with N less what the unjam took out.
    assert (t["inside"] + t["removed"] == n).all()
    assert (t["removed"] == (1 if unjam == "remove" else 0)).iloc[1:].all() and t["removed"].iloc[0] == 0
    assert len(f.packing) == n and sorted(f.labels) == list(range(n))
    f.packing.check_deposited()
    assert np.allclose(np.sort(f.packing.radii), np.sort(silo.radii))
    # The exits table is the avalanche sizes, disk by disk.
    assert f.exits.groupby("avalanche").size().reindex(t["avalanche"], fill_value=0).tolist() == t["s"].tolist()
    # A flow that goes on recirculates disks that already left once.
    assert f.exits["disk"].duplicated().any() or t["s"].sum() < n


def test_without_refill_the_silo_empties_and_the_flow_stops_when_it_runs_out(silo):
    f = granjam.flow(silo, 3.0, refill="none", avalanches=500, model=MODEL, seed=2)
    t = f.avalanches
    assert f.stopped == "ran_out" and t["ended"].iloc[-1] == "ran_out" and (t["ended"].iloc[:-1] == "jammed").all()
    assert (t["inside"].iloc[1:].to_numpy() == (t["inside"] - t["s"] - 1).iloc[:-1].to_numpy()).all()
    assert len(f.packing) == len(silo) - t["s"].sum() - t["removed"].sum()
    assert not f.exits["disk"].duplicated().any() and f.transient == 0
    # A stop on disks out ends with the avalanche that reaches it.
    g = granjam.flow(silo, 3.0, disks=40, model=MODEL, seed=2)
    assert g.stopped == "disks" and g.avalanches["s"].sum() >= 40 > g.avalanches["s"].iloc[:-1].sum()


def _blocking_arch_of(packing: granjam.Packing, opening: Opening) -> np.ndarray:
    """The arch containing the lowest disk over the opening, found again from scratch."""
    lo, hi = opening.interval
    x, y = packing.positions[:, 0], packing.positions[:, 1]
    over = np.flatnonzero((x >= lo) & (x <= hi))
    lowest = over[np.lexsort((over, y[over]))[0]]
    for members in granjam.arches(packing)["members"]:
        if lowest in members:
            return np.asarray(members)
    return np.array([lowest])


@pytest.mark.parametrize("unjam", UNJAMS)
def test_every_avalanche_ends_in_a_blocking_arch_and_every_unjam_in_a_valid_packing(silo, unjam):
    opening = Opening(3.0).placed(silo.width)
    state: dict = {}
    steps = flowing._avalanches(
        flowing._Start.fresh(silo),
        (opening,),
        MODEL,
        4,
        unjam=unjam,
        refill="recirculate",
        remove="over_opening",
        stream_of=lambda i: granjam.discharge_stream(4, i, opening),
        blast=(3.0, 1.0),
        gamma=1.0,
        limit=8,
        disks=None,
        state=state,
    )
    previous_end = None
    for step in steps:
        d = step.discharge
        d.packing.check_deposited()
        lo, hi = opening.interval
        over = (d.packing.positions[:, 0] >= lo) & (d.packing.positions[:, 0] <= hi)
        if d.jammed:
            assert np.array_equal(d.blocking_arch, _blocking_arch_of(d.packing, opening))
        else:
            # Ran out: nothing left over the opening, the rest in the side piles.
            assert not over.any() and not len(d.blocking_arch)
        if previous_end is not None:
            # The packing the avalanche started from, after the refill and the unjam.
            assert len(step.start_labels) == len(silo)
        previous_end = state["packing"]
        previous_end.check_deposited()
    assert len(state["packing"]) == len(silo)


def test_the_unjams_and_the_refill_leave_valid_packings_in_a_hopper_with_two_sizes():
    scene = granjam.Scene.hopper(60, opening=2.5, width=10.0)
    mix = granjam.random_initial(150, scene, seed=3, sizes=granjam.Bidisperse(1.3, 0.5))
    p = granjam.deposit(mix, scene, MODEL, seed=3)
    d = granjam.discharge(p, model=MODEL, seed=1)
    assert d.jammed
    rng = Rng(9)
    back = flowing._refilled(d.packing, p.radii[d.exited], MODEL, rng)
    back.check_deposited()
    assert len(back) == len(p) and np.array_equal(back.radii[: len(d.packing)], d.packing.radii)
    # The disks already in the silo did not move: only the new ones fell in.
    assert np.array_equal(back.positions[: len(d.packing)], d.packing.positions)
    blasted, lifted = flowing._blasted(back, p.scene.openings, MODEL, Rng(3), 2.5, 1.0)
    blasted.check_deposited()
    assert lifted > 0 and len(blasted) == len(p) and np.array_equal(blasted.radii, back.radii)
    f = granjam.flow(p, unjam="blast", avalanches=6, model=MODEL, seed=1)
    assert len(f.packing) == len(p)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"unjam": "jet"}, ValueError, "unjam"),
        ({"unjam": 1}, TypeError, "unjam"),
        ({"refill": "top"}, ValueError, "refill"),
        ({"remove": "highest"}, ValueError, "remove"),
        ({"avalanches": 0}, ValueError, "avalanches"),
        ({"avalanches": 2.5}, TypeError, "avalanches"),
        ({"disks": -1}, ValueError, "disks"),
        ({"avalanches": None}, ValueError, "avalanches= or disks="),
        ({"seed": -1}, ValueError, "seed"),
        ({"model": "natural"}, TypeError, "model"),
        ({"blast_radius": 0.0}, ValueError, "blast_radius"),
        ({"blast_strength": 1.5}, ValueError, "blast_strength"),
        ({"blast_strength": "x"}, TypeError, "blast_strength"),
        ({"gamma": -1.0}, ValueError, "gamma"),
        ({"gamma": float("nan")}, ValueError, "gamma"),
        ({"progress": 3}, TypeError, "progress"),
        ({"opening": "wide"}, TypeError, "opening"),
        ({"opening": 0.0}, ValueError, "aperture"),
        ({"opening": Opening(2.0, 9.0)}, ValueError, "base"),
    ],
)
def test_bad_arguments_are_refused_by_name(silo, kwargs, exc, match):
    args = {"opening": 3.0, "avalanches": 3} | kwargs
    with pytest.raises(exc, match=match):
        granjam.flow(silo, **args)


def test_a_flow_needs_a_deposited_packing():
    loose = granjam.Packing(np.array([[4.0, 3.0]]), np.array([[granjam.NONE, granjam.NONE]]), 8.0)
    with pytest.raises(ValueError):
        granjam.flow(loose, 2.0, avalanches=1)
    with pytest.raises(TypeError, match="packing"):
        granjam.flow(np.zeros((3, 2)), 2.0, avalanches=1)


def test_the_same_flow_on_any_number_of_threads(silo, flows):
    before = granjam.get_num_threads()
    try:
        for threads in (1, 2):
            granjam.set_num_threads(threads)
            f = granjam.flow(silo, 3.0, unjam="tap", avalanches=12, model=MODEL, seed=5)
            pd.testing.assert_frame_equal(f.avalanches, flows["tap"].avalanches)
            pd.testing.assert_frame_equal(f.exits, flows["tap"].exits)
            assert f.packing == flows["tap"].packing and np.array_equal(f.labels, flows["tap"].labels)
    finally:
        granjam.set_num_threads(before)
    # Another seed, another flow.
    other = granjam.flow(silo, 3.0, unjam="tap", avalanches=12, model=MODEL, seed=6)
    assert not other.avalanches["s"].equals(flows["tap"].avalanches["s"])


@pytest.mark.parametrize("unjam", UNJAMS)
def test_a_flow_resumed_from_its_last_packing_is_the_flow_run_at_once(silo, flows, unjam):
    whole = flows[unjam]
    part = granjam.flow(silo, 3.0, unjam=unjam, avalanches=5, model=MODEL, seed=5)
    for resumed in (part.resume(avalanches=12), part.resume(avalanches=8).resume(avalanches=12)):
        pd.testing.assert_frame_equal(resumed.avalanches, whole.avalanches)
        pd.testing.assert_frame_equal(resumed.exits, whole.exits)
        assert resumed.packing == whole.packing and np.array_equal(resumed.labels, whole.labels)
        assert (resumed.transient, resumed.stopped) == (whole.transient, whole.stopped)
    # A stop on disks out, and a silo that empties.
    by_disks = granjam.flow(silo, 3.0, unjam=unjam, disks=60, model=MODEL, seed=5)
    assert granjam.flow(silo, 3.0, unjam=unjam, disks=25, model=MODEL, seed=5).resume(disks=60).packing == (
        by_disks.packing
    )
    empties = granjam.flow(silo, 3.0, unjam=unjam, refill="none", avalanches=200, model=MODEL, seed=5)
    again = granjam.flow(silo, 3.0, unjam=unjam, refill="none", avalanches=3, model=MODEL, seed=5).resume(200)
    pd.testing.assert_frame_equal(again.avalanches, empties.avalanches)
    assert empties.resume(300).avalanches.equals(empties.avalanches)  # ran out: nothing more
    with pytest.raises(ValueError, match="avalanches must be >="):
        whole.resume(avalanches=3)
    with pytest.raises(ValueError, match="stop"):
        whole.resume()


def test_the_hazard_and_the_survival_of_a_flow(silo):
    f = granjam.flow(silo, 3.0, refill="none", avalanches=500, model=MODEL, seed=2)
    t = f.steady
    jams = int((t["ended"] == "jammed").sum())
    # One bin over every k: jams over trials, a run-out at risk up to s - 1.
    one = f.hazard([0, 10**6]).iloc[0]
    trials = int(t["s"].sum()) + jams  # s + 1 trials a jam, s a run-out
    assert (one["jams"], one["trials"]) == (jams, trials) and one["hazard"] == jams / trials
    km = f.survival()
    assert km["survival"].is_monotonic_decreasing and 0 < km["survival"].iloc[0] <= 1
    assert km["jams"].sum() == jams
    with pytest.raises(ValueError, match="block"):
        f.hazard([0, 10], block=0)


def test_under_remove_the_disks_on_the_base_beside_the_opening_never_move(silo, flows):
    """What makes a remove sequence its silo's (docs/notebook/sequences.md): a disk at rest
    on the base outside the opening is moved by neither the flow, nor the removal, nor
    the refill. A tap moves them."""
    lo, hi = Opening(3.0).placed(silo.width).interval
    x = silo.positions[:, 0]
    beside = np.flatnonzero((silo.supports[:, 0] == granjam.BASE) & ((x < lo) | (x > hi)))
    assert len(beside) >= 4
    for unjam, still in (("remove", True), ("tap", False)):
        f = flows[unjam]
        where = {int(label): k for k, label in enumerate(f.labels)}
        now = f.packing.positions[[where[int(i)] for i in beside]]
        assert np.array_equal(now, silo.positions[beside]) == still, unjam


def test_the_transient_rule():
    rng = np.random.default_rng(1)
    noise = rng.exponential(10.0, 400)
    assert flowing.mser_truncation(noise) <= 40
    # A start 20 avalanches long far above the rest is cut off.
    started = np.concatenate([np.full(20, 200.0), noise])
    assert 20 <= flowing.mser_truncation(started) <= 60
    assert flowing.mser_truncation([1.0] * 9) == 0
    with pytest.raises(ValueError, match="batch"):
        flowing.mser_truncation(noise, batch=0)


def test_a_flow_records_what_made_it(silo, flows):
    f = flows["blast"]
    assert f.model == MODEL and f.scene.openings == (Opening(3.0, 4.0),)
    assert (
        f.settings["unjam"] == "blast"
        and f.settings["blast_radius"] == flowing.BLAST_RADIUS
        and f.settings["n"] == len(silo)
    )
    assert set(f.avalanches.columns) >= {"s", "sweeps", "time", "inside", "ended", "k", "span", "reach", "members"}
    jammed = f.avalanches[f.avalanches["ended"] == "jammed"]
    assert (jammed["reach"] == jammed["span"] + 1.0).all() and (jammed["k"] > 0).all()
    mean, sem = f.mean_avalanche(block=2)
    assert mean == f.steady["s"].mean() and sem > 0
    assert "12 avalanches" in repr(f)


def test_two_openings_flow_and_count_by_opening():
    scene = granjam.Scene(14.0, openings=[Opening(2.5, 4.0), Opening(2.5, 10.0)])
    p = granjam.deposit(granjam.random_initial(200, scene, seed=2), scene, MODEL, seed=2)
    f = granjam.flow(p, avalanches=5, model=MODEL, seed=1)
    t = f.avalanches
    assert (t["s_0"] + t["s_1"] == t["s"]).all() and len(f.packing) == len(p)
    assert set(f.exits["opening"]) <= {0, 1}


@pytest.mark.validation
@pytest.mark.timeout(900)
def test_a_long_recirculating_sequence_stays_steady():
    """300 avalanches of a 600-disk silo at the default model (δ = 0.0062), D = 3, under
    remove + recirculate (about 30 s): N kept at every jam, every avalanche jammed
    or run out, and after the transient the first and second halves' mean sizes within
    three combined block errors (the sequence is steady)."""
    model = Model()
    p = granjam.deposit(granjam.random_initial(600, 10.0, seed=4), 10.0, model, seed=4)
    f = granjam.flow(p, 3.0, avalanches=300, model=model, seed=11)
    a = f.avalanches
    assert len(f.packing) == 600 and (a["inside"] + a["removed"] == 600).all()
    assert set(a["ended"]) <= {"jammed", "ran_out"} and (a.loc[a["ended"] == "jammed", "k"] > 0).all()
    t = f.steady
    assert len(t) >= 150
    half = len(t) // 2
    first, second = t["s"].iloc[:half].to_numpy(float), t["s"].iloc[half:].to_numpy(float)

    def sem(x):
        m = len(x) // 10
        return x[: m * 10].reshape(m, 10).mean(axis=1).std(ddof=1) / np.sqrt(m)

    assert abs(first.mean() - second.mean()) < 3 * np.hypot(sem(first), sem(second))


def test_a_blast_always_lifts_the_keystone_so_a_flow_never_stalls(silo):
    """The jet is aimed at the jam, not at a fixed place: a region about the opening's
    centre could be left empty under a dome of disks spanning more than it, and every
    later blast would then lift nothing (a flow stalled at s = 0; seen at N = 300, D = 3)."""
    opening = Opening(3.0).placed(silo.width)
    f = granjam.flow(silo, opening, unjam="blast", avalanches=40, model=MODEL, seed=5)
    assert (f.avalanches["s"].iloc[20:] > 0).sum() >= 5
    d = granjam.discharge(silo, opening=opening, model=MODEL, seed=7)
    lo, hi = opening.interval
    x, y = d.packing.positions.T
    over = np.flatnonzero((x >= lo) & (x <= hi))
    keystone = over[np.argmin(y[over])]
    blasted, lifted = flowing._blasted(d.packing, (opening,), MODEL, Rng(1), 1.0, 1.0)
    blasted.check_deposited()
    assert lifted >= 1 and blasted.positions[keystone, 1] > y[keystone]
