"""The δ → 0 derivations of docs/notebook/delta-limit.md, checked on the reference
kernel (bit for bit the plain kernel), stopped part-way by its move cap."""

from __future__ import annotations

import math

import pytest

from granjam import DepositionStuckError, Model
from granjam.packing import NONE
from granjam.reference import Rng
from granjam.reference.deposition import run_deposition

WIDTH = 10.0


def ride(seed: int, delta: float, moves: int, tilt: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Disk 1 rests on disk 0 at `tilt` from the vertical while disk 0 falls freely from
    y = 40; the run is stopped when a disk exceeds `moves` moves (the reference updates
    the positions in place, so they hold the state at that moment)."""
    b = (5.0, 40.0)
    a = (b[0] + math.sin(tilt), b[1] + math.cos(tilt))
    positions = [b, a]
    supports = [[NONE, NONE], [0, NONE]]
    with pytest.raises(DepositionStuckError):
        model = Model(kernel="plain", delta=delta)
        run_deposition(positions, supports, WIDTH, delta, Rng(seed), model, max_moves_per_disk=moves)
    return positions[0], positions[1]


@pytest.mark.parametrize("delta", [0.01, 0.0025])
@pytest.mark.parametrize("tilt", [0.3, 0.9])
def test_a_rider_on_a_falling_disk_falls_with_it_its_offset_frozen(delta, tilt):
    # The shuffled-sweep chain of docs/notebook/delta-limit.md: the rider touches its support for a
    # geometric number of sweeps, rolls exactly one step (an angle δ), then falls δ per
    # sweep with its support and never rolls again. If it rolled in every sweep in which
    # it moved first (half of them), it would turn by about moves·δ/2 (2.5 rad here) and
    # slide off. The angle is measured with the rider up to δ above contact, which
    # shrinks the one step's δ to 0.2–0.7 δ.
    moves = int(5.0 / delta)  # about 5 diameters of fall
    for seed in range(10):
        b, a = ride(seed, delta, moves, tilt)
        assert b[1] < 40.0 - 4.0, "the support fell"
        angle = math.atan2(a[0] - b[0], a[1] - b[1])
        assert abs(angle - tilt) <= 1.5 * delta, (seed, angle, tilt)
        gap = math.hypot(a[0] - b[0], a[1] - b[1]) - 1.0
        assert -1e-9 <= gap <= delta + 1e-9, (seed, gap)
