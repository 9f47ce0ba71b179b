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
