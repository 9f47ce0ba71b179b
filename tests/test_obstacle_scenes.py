"""Obstacle scenes everywhere a scene goes (issue 22, item 5): studies record the scene
whole and key it, run, resume and load; the CLI reads and prints scene TOML; exports
record the obstacles."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import Model, Scene, StudySpec

OBSTACLE = Scene(8.0, obstacles=[(4.0, 3.0, 0.75)])

TINY = StudySpec(
    model=Model(delta=0.05),
    scene=OBSTACLE,
    gammas=(0.7,),
    apertures=(2.0,),
    n=60,
    equilibration_taps=1,
    production_taps=4,
    save_every=2,
    replicas=2,
    seed=4,
    segment_taps=2,
    discharge_batch=2,
)


def test_a_spec_with_obstacles_records_the_scene_whole_and_keys_it():
    data = TINY.to_dict()
    assert data["scene"]["obstacles"] == [{"x": 4.0, "y": 3.0, "radius": 0.75}]
    assert "width" not in data  # the structured form, never the flat one
    assert StudySpec.from_dict(data) == TINY and StudySpec.from_toml(TINY.to_toml()) == TINY
    assert StudySpec.from_toml(TINY.to_toml()).key == TINY.key
    bare = TINY.replace(scene=Scene(8.0))
    assert "width" in bare.to_dict() and bare.key != TINY.key
    moved = TINY.replace(scene=Scene(8.0, obstacles=[(4.0, 3.5, 0.75)]))
    assert moved.key != TINY.key


def test_a_tiny_obstacle_study_runs_resumes_and_loads(tmp_path):
    whole = granjam.run_study(tmp_path / "whole", TINY, progress=False)
    assert whole.complete and len(whole.packings) == 2 * 2 and len(whole.discharges) == 2 * 2
    assert np.isfinite(whole.series["phi"]).all()
    for i in range(len(whole.packings)):
        assert whole.packing(i).scene == TINY.scene
    # Loaded from its folder: the same scene, the same results.
    loaded = granjam.load(tmp_path / "whole")
    assert loaded.spec == TINY and loaded.spec.scene.obstacles == TINY.scene.obstacles
    pd.testing.assert_frame_equal(loaded.discharges, whole.discharges)
    # A study that lost a unit of work resumes to the same results.
    folder = tmp_path / "resumed"
    granjam.run_study(folder, TINY, progress=False)
    for part in sorted((folder / "discharges").glob("*.parquet"))[:1]:
        part.unlink()
    assert not granjam.load(folder).complete
    resumed = granjam.run_study(folder, TINY, progress=False)
    assert resumed.complete
    pd.testing.assert_frame_equal(resumed.discharges, whole.discharges)
    pd.testing.assert_frame_equal(resumed.series, whole.series)
    # The same study without its obstacle is another study: its folder refuses it.
    with pytest.raises(ValueError, match="scene|obstacle"):
        granjam.run_study(folder, TINY.replace(scene=Scene(8.0)), progress=False)
