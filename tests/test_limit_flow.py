"""The projected unit-speed flow of issue 33's rule screening (``lab/limit_flow.py``): analytic
times and places, convergence in its step, the small scenes it reproduces and the pour it
does not (``docs/notebook/delta-limit.md``, "The projected flow per cluster")."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import granjam

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
import limit_flow  # noqa: E402
from limit_flow import VARIANTS, FlowPour, far_fraction  # noqa: E402

STACK3 = np.array([[2.0, 1.5], [2.35, 2.6], [2.8, 3.7]])
COLUMN10 = np.array([[3.0 + 0.3 * np.sin(1.7 * i), 1.0 + 1.05 * i] for i in range(10)])


def test_a_lone_disk_lands_after_its_height_of_model_time():
    pour = FlowPour([[3.0, 7.25]], 10.0, h=0.01).run()
    assert pour.closed and pour.check() == []
    assert pour.x[0] == pytest.approx([3.0, 0.5], abs=1e-12)
    assert pour.t == pytest.approx(6.75, abs=1e-9)


def test_a_disk_landing_off_centre_rolls_at_unit_speed_down_its_pivot_to_the_base():
    # Disk 1 lands on disk 0 at dx = 0.3, then rolls down the unit circle about it: the time
    # is the fall plus the angle, each to within a step.
    h = 0.001
    pour = FlowPour([[2.0, 0.5], [2.3, 3.0]], 10.0, h=h).run()
    assert pour.closed and pour.check() == []
    assert pour.x[1] == pytest.approx([3.0, 0.5], abs=1e-6)
    landing = 3.0 - (0.5 + math.sqrt(0.91))
    assert pour.t == pytest.approx(landing + math.atan2(math.sqrt(0.91), 0.3), abs=2 * h)
    assert not pour.jammed.any()


@pytest.mark.parametrize("start, width", [(STACK3, 5.0), (COLUMN10, 6.0)], ids=["stack3", "column10"])
@pytest.mark.parametrize("variant", ["symmetric", "lower-first"])
def test_the_flow_ends_where_the_stepped_kernels_end_on_the_leaning_stack_and_column(start, width, variant):
    # Riders on rolling disks, the case the pairwise rules split on: only the projected fall
    # reproduced them there (tests/test_limit_rules.py); the flow per cluster does too.
    stepped = granjam.deposit(start, width, granjam.Model(kernel="plain", delta=0.000625), seed=0).positions
    pour = FlowPour(start, width, h=0.005, **VARIANTS[variant]).run()
    assert pour.closed and pour.check() == []
    assert np.abs(pour.x - stepped).max() < 1e-4


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_every_variant_closes_valid_and_converges_in_its_step(variant):
    start = granjam.random_initial(30, 6.0, seed=3)
    coarse = FlowPour(start, 6.0, h=0.01, **VARIANTS[variant]).run()
    fine = FlowPour(start, 6.0, h=0.005, **VARIANTS[variant]).run()
    for pour in (coarse, fine):
        assert pour.closed and pour.check() == []
        assert pour.max_overlap < 1e-9
    # No disk ends elsewhere when the step halves: the flow has a limit on this pour.
    assert far_fraction(coarse.x, fine.x) == 0.0
    assert np.abs(coarse.x - fine.x).max() < 0.05


def test_the_symmetric_flow_packs_a_pour_of_60_denser_than_the_stepped_kernels():
    # The screen's headline (docs/data/limit_flow): the flow has a limit, but not the stepped
    # kernels' one. Most disks end elsewhere and the pile is lower.
    start, width = granjam.random_initial(60, 8.0, seed=11), 8.0
    stepped = granjam.deposit(start, width, granjam.Model(kernel="plain", delta=0.0062), seed=0).positions
    pour = FlowPour(start, width, h=0.01).run()
    assert pour.closed and pour.check() == []
    assert far_fraction(stepped, pour.x) > 0.5
    assert pour.x[:, 1].mean() < stepped[:, 1].mean() - 0.2


@pytest.mark.parametrize(
    "options, message",
    [
        (dict(h=0.0), "h must be positive"),
        (dict(h=-0.01), "h must be positive"),
        (dict(h=0.01, coupling="heaviest-first"), "coupling must be one of"),
        (dict(h=0.01, hold="never"), "hold must be one of"),
    ],
)
def test_bad_options_are_refused_by_name(options, message):
    with pytest.raises(ValueError, match=message):
        FlowPour(STACK3, 5.0, **options)


def test_starting_centres_of_the_wrong_shape_are_refused():
    with pytest.raises(ValueError, match="start must be an"):
        FlowPour([1.0, 2.0, 3.0], 5.0, h=0.01)


def test_the_report_refuses_a_run_of_another_version(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    stepped = granjam.deposit(STACK3, 5.0, granjam.Model(kernel="plain", delta=0.0062), seed=0).positions
    np.savetxt(out / "stack3_stepped_d0.000625_s0.csv", stepped, delimiter=",", header="x,y", comments="")
    np.savetxt(out / "stack3_symmetric_h0.02.csv", stepped, delimiter=",", header="x,y", comments="")
    (out / "stack3_symmetric_h0.02.json").write_text('{"engine": "0000000000000000"}')
    args = type("Args", (), dict(out=str(out), data=str(tmp_path / "data")))
    with pytest.raises(SystemExit, match="another version of the prototype"):
        limit_flow.cmd_report(args)


def test_the_reports_phi_is_granjams_on_a_valid_packing():
    # The report measures φ through the core (the flow's O(h²) overlaps are refused by
    # granjam.Packing); on a valid packing it must be granjam.packing_fraction's.
    packing = granjam.deposit(granjam.random_initial(200, 12.0, seed=5), 12.0, granjam.Model(delta=0.01), seed=0)
    measured = limit_flow.measures(packing.positions, 12.0)
    assert measured["phi"] == granjam.packing_fraction(packing)
    assert measured["mean_y"] == pytest.approx(packing.positions[:, 1].mean())
    assert math.isnan(limit_flow.measures(packing.positions[:3], 12.0)["phi"])  # no bulk window


def test_a_step_is_planned_again_when_a_disk_outruns_its_reach(monkeypatch):
    # With a reach of half a step's fall, a disk falling onto another from farther away is
    # left out of its constraints and ends inside it (an overlap of 3.6e-3 here without the
    # replanning, checked); each such step is planned again with the reach its fastest disk
    # needs.
    monkeypatch.setattr(limit_flow, "REACH", 0.5)
    pour = FlowPour(granjam.random_initial(30, 6.0, seed=3), 6.0, h=0.01, coupling="lower-first").run()
    assert pour.counts["replanned_steps"] > 0
    assert pour.closed and pour.check() == []
    assert pour.max_overlap < 1e-9


def test_the_frozen_reading_with_the_stepped_hold_is_the_closest_on_the_pour_of_60():
    # Each disk projected on the others where they stand, and held by any two contacts on
    # opposite sides (the stepped kernels' reading of a move): 4 or 5 of the 60 disks end
    # elsewhere and φ is within the stepped kernel's own spread (docs/data/limit_flow).
    start, width = granjam.random_initial(60, 8.0, seed=11), 8.0
    stepped = granjam.deposit(start, width, granjam.Model(kernel="plain", delta=0.000625), seed=0).positions
    pour = FlowPour(start, width, h=0.005, **VARIANTS["frozen-hold-any"]).run()
    assert pour.closed and pour.check() == []
    assert far_fraction(stepped, pour.x) < 0.15
    assert abs(limit_flow.measures(pour.x, width)["phi"] - limit_flow.measures(stepped, width)["phi"]) < 0.005


def test_the_tap_scales_heights_then_disorders_without_overlaps():
    packing = granjam.deposit(granjam.random_initial(80, 8.0, seed=2), 8.0, granjam.Model(delta=0.01), seed=0)
    x = packing.positions
    expanded = limit_flow.shake(x, 8.0, gamma=1.0, rng=np.random.default_rng(0), loops=0)
    assert np.array_equal(expanded[:, 0], x[:, 0]) and np.allclose(expanded[:, 1], 2.0 * x[:, 1])
    shaken = limit_flow.shake(x, 8.0, gamma=1.0, rng=np.random.default_rng(0))
    gaps = np.hypot(*(shaken[:, None, :] - shaken[None, :, :]).transpose(2, 0, 1)) + 9 * np.eye(len(x))
    assert gaps.min() >= 1.0 and (shaken[:, 1] >= 0.5).all()
    assert ((shaken[:, 0] >= 0.5) & (shaken[:, 0] <= 7.5)).all()
    assert np.abs(shaken - expanded).max() > 0.5  # 20 loops of steps up to A - 1 = 1 moved them


def test_a_chain_of_taps_is_extended_where_it_stopped(tmp_path):
    def taps(n):
        args = type(
            "Args", (), dict(out=str(tmp_path), scene="pour60", gamma=1.0, taps=n, seed=0, rules=["stepped-0.0062"])
        )
        limit_flow.cmd_taps(args)
        return np.genfromtxt(tmp_path / "taps_pour60_g1_stepped-0.0062_s0.csv", delimiter=",", names=True)

    first = taps(2)
    assert len(first) == 3 and np.isfinite(first["phi"]).all()
    extended = taps(4)
    assert len(extended) == 5
    assert np.array_equal(extended["phi"][:3], first["phi"])
    # The same chain run whole ends in the same place: the taps' streams are per tap.
    whole = tmp_path / "whole"
    args = type("Args", (), dict(out=str(whole), scene="pour60", gamma=1.0, taps=4, seed=0, rules=["stepped-0.0062"]))
    limit_flow.cmd_taps(args)
    again = np.genfromtxt(whole / "taps_pour60_g1_stepped-0.0062_s0.csv", delimiter=",", names=True)
    assert np.array_equal(again["phi"], extended["phi"])


def test_a_chain_of_taps_by_another_version_is_refused(tmp_path):
    chain = tmp_path / "taps_pour300_g1_frozen-hold-any-0.005_s0.csv"
    chain.write_text("tap,mean_y,phi,z,cpu_s,problems,engine\n0,10.0,0.75,3.0,1.0,,0000000000000000\n")
    args = type("Args", (), dict(out=str(tmp_path), scene="pour300", gamma=1.0, data=str(tmp_path / "data")))
    with pytest.raises(SystemExit, match="holds depositions by"):
        limit_flow.cmd_taps_report(args)
