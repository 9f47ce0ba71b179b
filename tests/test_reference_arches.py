"""The pure-Python reference kernel against the Rust core: the arches of hand-built
packings.

Both kernels get the same arguments and seeds and must reach the same result:
positions within 1e-9 (in practice bit for bit), identical supports, arches, exit
orders and move counts. Every reference result is also checked against the
invariants of a deposit (``Packing.check_deposited``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

reference = pytest.importorskip(
    "granjam.reference", reason="granjam.reference needs granjam.packing, which needs the built granjam._core"
)
from reference_agreement import (  # noqa: E402
    assert_same_arches,
)

from granjam.packing import BASE, NONE, RIGHT_WALL, Packing  # noqa: E402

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
