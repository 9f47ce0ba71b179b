"""Checks shared by the tests of scenes with fixed bodies (obstacles, walls): a chain's
tap against the reference kernel's, and a tiny study that runs, resumes and loads."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import Model


def chain_tap_and_reference(scene, n, fixed_bodies, gamma=0.7, radii=None):
    """The plain kernel's chain continued from its state at tap 1 (``_core.chain_segments``)
    and the reference's tap of the same positions and random stream.

    ``fixed_bodies`` are the reference ``tap_in_place``'s trailing arguments (the
    obstacles, then the walls). Returns ``(out, end, positions, supports, ref_rng)``:
    the core's result, its chain state after tap 2, and the reference's lists and Rng.
    ``radii`` (one per disk, or None) are the chain's disks' radii.
    """
    reference = pytest.importorskip("granjam.reference")
    from granjam import _core
    from granjam._checks import amplitude_of
    from granjam.reference.tapping import tap_in_place

    model = Model(delta=0.04, kernel="plain")
    protocol = granjam.Protocol(n=n, equilibration_taps=1, production_taps=1, save_every=1, margin=1.0, seed=5)
    a = amplitude_of(gamma, None)
    args = (model.to_dict(), scene.to_dict(), protocol.to_dict(), a)
    state = _core.chain_segments(*args, [(0, None)], 1, 1, radii)[4][0]
    out = _core.chain_segments(*args, [(0, state)], 2, 1, radii)
    _, pos, sup, rng = state
    positions = [tuple(map(float, q)) for q in pos]
    supports = [list(map(int, q)) for q in sup]
    ref_rng = reference.Rng(rng)
    sized = {} if radii is None else {"radii": list(map(float, radii))}
    tap_in_place(positions, supports, scene.width, a, model, ref_rng, *fixed_bodies, **sized)
    return out, out[4][0], positions, supports, ref_rng


def assert_study_runs_resumes_and_loads(tmp_path, spec, bodies, other_scene, refused):
    """``spec`` (2 replicas, 2 packings each) runs; every packing keeps the scene; it
    loads back with the same scene (its ``bodies`` attribute compared) and results; a
    folder that lost a unit resumes to the same results; the same study in
    ``other_scene`` is refused by that folder with a message matching ``refused``."""
    whole = granjam.run_study(tmp_path / "whole", spec, progress=False)
    assert whole.complete and len(whole.packings) == 2 * 2 and len(whole.discharges) == 2 * 2
    assert np.isfinite(whole.series["phi"]).all()
    for i in range(len(whole.packings)):
        assert whole.packing(i).scene == spec.scene
    # Loaded from its folder: the same scene, the same results.
    loaded = granjam.load(tmp_path / "whole")
    assert loaded.spec == spec and getattr(loaded.spec.scene, bodies) == getattr(spec.scene, bodies)
    pd.testing.assert_frame_equal(loaded.discharges, whole.discharges)
    # A study that lost a unit of work resumes to the same results.
    folder = tmp_path / "resumed"
    granjam.run_study(folder, spec, progress=False)
    for part in sorted((folder / "discharges").glob("*.parquet"))[:1]:
        part.unlink()
    assert not granjam.load(folder).complete
    resumed = granjam.run_study(folder, spec, progress=False)
    assert resumed.complete
    pd.testing.assert_frame_equal(resumed.discharges, whole.discharges)
    pd.testing.assert_frame_equal(resumed.series, whole.series)
    # The same study in another scene is another study: its folder refuses it.
    with pytest.raises(ValueError, match=refused):
        granjam.run_study(folder, spec.replace(scene=other_scene), progress=False)
