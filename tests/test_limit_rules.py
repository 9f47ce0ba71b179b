"""The event-driven prototype of issue 33's rule screening (``lab/limit_rules.py``): exact
event times on analytic cases, its invariant, and the screening's headline on the smallest
scene, a rider on a rolling disk."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import granjam

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
import limit_rules  # noqa: E402
from limit_rules import LimitPour  # noqa: E402

STACK3 = np.array([[2.0, 1.5], [2.35, 2.6], [2.8, 3.7]])


def test_a_lone_disk_lands_after_its_height_of_model_time():
    pour = LimitPour([[3.0, 7.25]], 10.0).run()
    assert pour.check() == []
    assert pour.positions()[0] == pytest.approx([3.0, 0.5], abs=1e-12)
    assert pour.t == pytest.approx(6.75, abs=1e-12)


def test_a_disk_landing_off_centre_rolls_down_its_pivot_to_the_base():
    # Disk 1 lands on disk 0 (on the base) at dx = 0.3, when its centre is sqrt(1 - 0.09)
    # above the pivot's, then rolls at unit speed down the unit circle to the base.
    pour = LimitPour([[2.0, 0.5], [2.3, 3.0]], 10.0).run()
    assert pour.check() == []
    assert pour.positions()[1] == pytest.approx([3.0, 0.5], abs=1e-9)
    landing = 3.0 - (0.5 + math.sqrt(0.91))
    assert pour.t == pytest.approx(landing + math.atan2(math.sqrt(0.91), 0.3), abs=1e-9)
    assert pour.counts["landings"] == 2 and pour.counts["contacts"] == 3  # two landings, one disk


# On this pour of 30 disks two rules close (end at rest without the chatter rule) and two do
# not: a relative roller pressed into a wall by its moving support loses and retakes the wall
# at one instant, and the mean of a fall and a roll leaves a receding support that a fall
# would press (docs/notebook/delta-limit.md, "Screening the rules").
CLOSES = {"rigid": True, "relative": False, "fall": True, "mean": False}


@pytest.mark.parametrize("rider", limit_rules.RIDERS)
def test_the_rules_that_close_end_valid(rider):
    pour = LimitPour(granjam.random_initial(30, 6.0, seed=3), 6.0, rider=rider, max_events=3000)
    pour.debug = True  # no overlap and every contact touching, after every event
    try:
        pour.run()
        closed = pour.counts["holds"] == 0
    except limit_rules.ZenoError:
        closed = False
    assert closed == CLOSES[rider]
    if closed:
        assert pour.check() == []


def test_a_rider_on_a_rolling_disk_ends_as_in_the_stepped_limit_only_under_the_projected_fall():
    # stack3: disk 2 lands on disk 1 while disk 1 rolls off disk 0. The stepped kernels at
    # every step (0.0062 ... 0.000625) and sweep order put it in the pocket between 0 and 1;
    # carried rigidly (or rolling relative to its support) it rolls off to the base.
    stepped = granjam.deposit(STACK3, 5.0, granjam.Model(kernel="plain", delta=0.000625), seed=0).positions
    assert stepped[2] == pytest.approx([2.5, 0.5 + math.sqrt(0.75)], abs=1e-6)
    fall = LimitPour(STACK3, 5.0, rider="fall").run()
    assert fall.check() == [] and np.allclose(fall.positions(), stepped, atol=1e-6)
    for rider in ("rigid", "relative"):
        carried = LimitPour(STACK3, 5.0, rider=rider).run()
        assert carried.check() == []
        assert carried.positions()[2] == pytest.approx([4.0, 0.5], abs=1e-6)


def test_a_rule_that_is_not_one_is_refused_by_name():
    with pytest.raises(ValueError, match="rider must be one of"):
        LimitPour(STACK3, 5.0, rider="sticky")
