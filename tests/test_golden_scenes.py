"""The bits of scenes with fixed bodies (walls, hoppers, obstacles, a wall's free end,
disks of two sizes among them) under both kernels, as ``tools/record_golden_scenes.py``
recorded them in ``tests/data/golden_scenes.json``. A change that moves them by design
re-records the file in the same commit and says why in the CHANGELOG; any other change
that moves them is a bug."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import record_golden_scenes  # noqa: E402

RECORDED = {k: v for k, v in json.loads(record_golden_scenes.OUT.read_text()).items() if not k.startswith("_")}


@pytest.fixture(scope="module")
def now() -> dict[str, str]:
    return record_golden_scenes.current()


def test_every_scene_kind_and_both_kernels_are_recorded():
    names = {k.split("/")[0] for k in RECORDED}
    assert names == set(record_golden_scenes.scenes())
    assert {k.split("/", 1)[1] for k in RECORDED} == {
        f"{what}/{kernel}" for what in ("deposit", "tap", "discharge") for kernel in ("plain", "fast")
    }


@pytest.mark.parametrize("case", sorted(RECORDED))
def test_the_scenes_keep_their_recorded_bits(now, case):
    assert now[case] == RECORDED[case]


@pytest.mark.validation
@pytest.mark.timeout(600)
def test_the_hopper_cells_rerun_for_issue_31_keep_their_bits():
    # Issue 31 changed the bits of walls' ends and of shared vertices; the hopper study's
    # statistics must not move. Three hopper cells of the paper's box (60° and 30° at
    # D = 3, 45° at D = 2.5; N = 700, Γ = 1, 40 taps, 30 discharges each, the fast kernel)
    # gave this hash before the change (7c049a8) and after it: the hoppers' disks never
    # fall onto a wall's end or slide past a shared vertex.
    import hashlib

    import numpy as np

    import granjam
    from granjam import Model, Scene

    model = Model(kernel="fast")
    digest = hashlib.sha256()
    means = []
    for angle, d in [(60, 3.0), (30, 3.0), (45, 2.5)]:
        scene = Scene.hopper(angle, opening=d, width=24.78)
        p = granjam.deposit(granjam.random_initial(700, scene=scene.closed(), seed=7), scene.closed(), model, seed=7)
        sizes = []
        for k in range(40):
            p = granjam.tap(p, gamma=1.0, model=model, seed=100 + k)
            digest.update(p.positions.tobytes())
            if k >= 10:
                out = granjam.discharge(p, model=model, seed=k, opening=scene.openings[0])
                sizes.append(out.avalanche_size)
                digest.update(out.packing.positions.tobytes())
        means.append(np.mean(sizes))
    assert digest.hexdigest()[:16] == "a32bdfca045ff1e3"
    assert means == pytest.approx([250.4, 65.53333333333333, 33.43333333333333])
