"""Seeing a discharge: snapshots equal the discharge they record, and the animation is written."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model
from granjam.animation import animate_discharge, discharge_frames


@pytest.fixture(scope="module")
def packing():
    m = Model(delta=0.02)
    p = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0, m, seed=1)
    return granjam.tap(p, 1.0, model=m, seed=2)


def test_snapshots_record_the_plain_discharge(packing):
    frames = discharge_frames(packing, 2.5, model=Model(delta=0.02), seed=3, every=5)
    d = granjam.discharge(packing, 2.5, model=Model(delta=0.02, kernel="plain"), seed=3)
    assert frames.exited.tolist() == d.exited.tolist() and frames.kept.tolist() == d.kept.tolist()
    assert frames.blocking_arch.tolist() == d.blocking_arch.tolist()
    np.testing.assert_array_equal(frames.positions[0], packing.positions)
    np.testing.assert_array_equal(frames.positions[-1][d.kept], d.packing.positions)
    assert frames.exited_count[0] == 0 and frames.exited_count[-1] == d.avalanche_size
    assert np.all(np.diff(frames.exited_count) >= 0) and len(frames) > 2
    assert frames.present(len(frames) - 1).sum() == len(d.packing)


def test_animation_is_written_and_bad_names_refused(packing, tmp_path):
    frames = discharge_frames(packing, 2.0, model=Model(delta=0.05), seed=1, every=10)
    path = animate_discharge(frames, tmp_path / "d.gif", fps=5)
    assert path.stat().st_size > 1000 and path.read_bytes()[:3] == b"GIF"
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        animate_discharge(frames, tmp_path / "d.png")
    with pytest.raises(ValueError, match="every"):
        discharge_frames(packing, 2.0, every=0)
