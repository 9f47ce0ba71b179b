"""Continuous recirculation (granjam.flow(refill="continuous"), issue 32): every disk out
is put back while the silo flows, so N holds at every moment and a wide opening flows
until the flow's disks are out; each avalanche is the plain discharge until its first
disk out; every avalanche ends jammed in a blocking arch, or stopped; a resume is the
flow run at once; bad arguments are refused by name."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import Model, Opening

MODEL = Model(delta=0.02)
UNJAMS = ("remove", "blast", "tap")


@pytest.fixture(scope="module")
def silo() -> granjam.Packing:
    p = granjam.deposit(granjam.random_initial(180, 8.0, seed=1), 8.0, MODEL, seed=1)
    return granjam.tap(p, gamma=0.6, model=MODEL, seed=2)


@pytest.mark.parametrize("unjam", UNJAMS)
def test_n_holds_and_every_avalanche_ends_jammed_or_stopped(silo, unjam):
    f = granjam.flow(silo, 3.0, unjam=unjam, refill="continuous", disks=400, avalanches=40, model=MODEL, seed=5)
    t, n = f.avalanches, len(silo)
    assert (t["inside"] == n).all()
    assert len(f.packing) == n and np.array_equal(f.labels, np.arange(n))
    f.packing.check_deposited()
    jammed = t["ended"] == "jammed"
    # A jam names its blocking arch; a stop (the last avalanche, at the flow's disks) none.
    assert (t.loc[jammed, "k"] >= 1).all()
    assert set(t["ended"]) <= {"jammed", "stopped"}
    if f.stopped == "disks":
        assert t["ended"].iloc[-1] in ("stopped", "jammed")
        assert t["s"].sum() >= 400
        if t["ended"].iloc[-1] == "stopped":
            # The openings close at the flow's last disk: exactly its disks are out.
            assert t["s"].sum() == 400 and t["k"].iloc[-1] == 0
    assert (t["ended"].iloc[:-1] == "jammed").all()
    # The exits are the avalanche sizes, disk by disk, and disks leave more than once.
    assert f.exits.groupby("avalanche").size().reindex(t["avalanche"], fill_value=0).tolist() == t["s"].tolist()
    assert f.exits["disk"].duplicated().any() or t["s"].sum() < n


def test_a_wide_opening_flows_until_the_disks_are_out(silo):
    # At D = 5 in a box 8 wide the silo does not jam before 1500 disks are out: one
    # avalanche, stopped, of exactly 1500 disks (more than eight times the silo's 180).
    f = granjam.flow(silo, 5.0, refill="continuous", disks=1500, model=MODEL, seed=3)
    t = f.avalanches
    assert len(t) == 1 and t["ended"].iloc[0] == "stopped" and t["s"].iloc[0] == 1500
    assert f.stopped == "disks" and len(f.packing) == len(silo)
    # Steady flow: after a transient (the tapped start drains at 3.8 disks per unit of
    # time, then settles at about 2.3; measured), the exits of the next two thirds come
    # at the same pace. A silo that emptied would slow down; one whose returns piled up
    # above the entry would too.
    sweeps = f.exits["sweep"].to_numpy()
    first, second = np.diff(sweeps[500:1000]).mean(), np.diff(sweeps[1000:]).mean()
    assert 0.75 < first / second < 1.33


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_the_first_avalanche_is_the_discharge_until_its_first_disk_out(silo, kernel):
    model = MODEL.replace(kernel=kernel)
    d = granjam.discharge(silo, opening=Opening(3.0), model=model, seed=7)
    f = granjam.flow(silo, Opening(3.0), refill="continuous", disks=100, avalanches=1, model=model, seed=7)
    out = f.exits[f.exits["avalanche"] == 0]
    if d.avalanche_size == 0:
        assert len(out) == 0
        return
    assert out["disk"].iloc[0] == d.exited[0] and out["x"].iloc[0] == d.exit_positions[0, 0]


def test_a_resume_is_the_flow_run_at_once(silo):
    args = dict(unjam="blast", refill="continuous", disks=10_000, model=MODEL, seed=4)
    whole = granjam.flow(silo, 3.0, avalanches=10, **args)
    part = granjam.flow(silo, 3.0, avalanches=4, **args)
    resumed = part.resume(avalanches=10, disks=10_000)
    pd.testing.assert_frame_equal(resumed.avalanches, whole.avalanches)
    pd.testing.assert_frame_equal(resumed.exits, whole.exits)
    assert resumed.packing == whole.packing


def test_refusals_name_the_argument(silo):
    with pytest.raises(ValueError, match="disks="):
        granjam.flow(silo, 3.0, refill="continuous", avalanches=3)
    stopped = granjam.flow(silo, 5.0, refill="continuous", disks=50, model=MODEL, seed=3)
    assert stopped.avalanches["ended"].iloc[-1] == "stopped"
    with pytest.raises(ValueError, match="new call"):
        stopped.resume(disks=100)
    with pytest.raises(ValueError, match="disks="):
        stopped.resume(avalanches=5)
    with pytest.raises(ValueError, match="at_base"):
        granjam.flow(silo, 3.0, refill="continuous", disks=10, model=MODEL.replace(exit_rule="fall_through"))


def test_the_same_continuous_flow_on_any_number_of_threads(silo):
    args = dict(unjam="tap", refill="continuous", disks=300, avalanches=20, model=MODEL, seed=8)
    before = granjam.get_num_threads()
    try:
        flows = []
        for threads in (1, 2):
            granjam.set_num_threads(threads)
            flows.append(granjam.flow(silo, 3.0, **args))
    finally:
        granjam.set_num_threads(before)
    a, b = flows
    pd.testing.assert_frame_equal(a.avalanches, b.avalanches)
    pd.testing.assert_frame_equal(a.exits, b.exits)
    assert a.packing == b.packing
    # Another seed, another flow: the recirculation's stream is the flow's.
    other = granjam.flow(silo, 3.0, **(args | {"seed": 9}))
    assert not other.exits["x"].equals(a.exits["x"])


def test_a_jam_broken_at_one_opening_only_leaves_the_other_blocked():
    # Two openings far apart in a wide box: the air jet at opening 0 only. Opening 1's
    # blocking arch stands through every later avalanche unless the flow at 0 frees
    # it, which far apart it cannot reach: opening 1 lets nothing out after the first jam.
    p = granjam.deposit(granjam.random_initial(300, 16.0, seed=3), 16.0, MODEL, seed=3)
    openings = [Opening(3.0, 4.0), Opening(3.0, 12.0)]
    args = dict(unjam="blast", refill="continuous", disks=2000, avalanches=8, model=MODEL, seed=2)
    one = granjam.flow(p, openings, unjam_only=0, **args)
    both = granjam.flow(p, openings, **args)
    t = one.avalanches
    assert (t["ended"].iloc[:-1] == "jammed").all() and len(t) >= 3
    assert (t["s_1"].iloc[1:] == 0).all(), t[["s_0", "s_1"]]
    assert (t["s_0"].iloc[1:] > 0).any()
    assert both.avalanches["s_1"].iloc[1:].sum() > 0
    assert one.settings["unjam_only"] == 0 and "unjam_only" not in both.settings
    # A resume keeps the rule.
    part = granjam.flow(p, openings, unjam_only=0, **(args | {"avalanches": 3}))
    pd.testing.assert_frame_equal(part.resume(avalanches=8, disks=2000).avalanches, t)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"unjam_only": 2}, ValueError, "unjam_only"),
        ({"unjam_only": -1}, ValueError, "unjam_only"),
        ({"unjam_only": 1.0}, TypeError, "unjam_only"),
        ({"unjam_only": True}, TypeError, "unjam_only"),
        ({"unjam_only": 0, "unjam": "tap"}, ValueError, "whole silo"),
    ],
)
def test_unjam_only_is_checked(silo, kwargs, exc, match):
    openings = [Opening(2.5, 2.0), Opening(2.5, 6.0)]
    with pytest.raises(exc, match=match):
        granjam.flow(silo, openings, **({"unjam": "blast", "avalanches": 2} | kwargs))
