"""Studies whose items open several openings at once (issue 22): a silo with two outlets
through the study runner, its files, its key and its report."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model, Opening, Protocol, Scene, StudySpec
from granjam.study.storage import read_table

W = 9.0
TWO = (Opening(2.0, 3.0), Opening(2.0, 6.0))
UNEQUAL = (Opening(1.5, 2.0), Opening(2.5, 7.0))
SPEC = StudySpec(
    model=Model(kernel="plain", delta=0.05, mc_loops=5),
    scene=Scene(width=W),
    protocol=Protocol(n=80, equilibration_taps=1, production_taps=4, save_every=2, replicas=2, seed=1),
    gammas=(1.0,),
    openings=[2.0, TWO, list(UNEQUAL)],
    segment_taps=5,
    discharge_batch=3,
)


def test_a_group_is_kept_as_a_tuple_and_named_by_its_widths():
    assert SPEC.openings == (Opening(2.0, W / 2), TWO, UNEQUAL)
    assert SPEC.has_groups and not SPEC.replace(openings=[2.0, 2.5]).has_groups
    assert SPEC.apertures[:2] == (2.0, 2.0) and np.isnan(SPEC.apertures[2])
    # A group of one opening is that opening.
    assert SPEC.replace(openings=[[Opening(2.0, 3.0)]]).openings == (Opening(2.0, 3.0),)


def test_a_study_with_groups_reads_back_with_the_same_key():
    assert "openings" in SPEC.to_dict() and isinstance(SPEC.to_dict()["openings"][1], list)
    assert StudySpec.from_dict(SPEC.to_dict()).key == SPEC.key
    assert StudySpec.from_toml(SPEC.to_toml()).key == SPEC.key
    # The single openings keep the flat form and the key every study recorded.
    flat = SPEC.replace(openings=[2.0, 2.5])
    assert "apertures" in flat.to_dict()


@pytest.mark.parametrize(
    ("openings", "words"),
    [
        ([(Opening(2.0, 3.0), Opening(2.0, 4.0))], "overlap"),
        ([(Opening(2.0, 6.0), Opening(2.0, 3.0))], "left to right"),
        ([()], "at least one opening"),
        ([TWO, list(TWO)], "distinct"),
        ([(Opening(2.0, 3.0), Opening(2.0, 9.5))], "on the base"),
    ],
)
def test_bad_groups_are_refused_before_any_tap(openings, words):
    with pytest.raises(ValueError, match=words):
        SPEC.replace(openings=openings)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("groups") / "s"
    return folder, granjam.run_study(folder, SPEC, threads=2, progress=False)


def test_the_runner_records_each_opening_of_a_group(study):
    folder, done = study
    dis = done.discharges
    assert len(dis) == len(SPEC.openings) * SPEC.packings_per_gamma
    # Each row is granjam.discharges of the study's packings, group by group, bit for bit.
    out = granjam.discharges(done.packings_of(1.0), SPEC.openings, None, SPEC.model, 1)
    mine = dis.sort_values(["packing", "openings"]).reset_index(drop=True)
    theirs = out.sort_values(["packing", "openings"]).reset_index(drop=True)
    assert mine["s"].tolist() == theirs["s"].tolist()
    assert mine["openings"].tolist() == theirs["openings"].tolist()
    for (_, a), (_, b) in zip(mine.iterrows(), theirs.iterrows()):
        m = a["openings"].count("+") + 1
        assert a["s_by_opening"].tolist() == [b[f"s_{i}"] for i in range(m)]
        assert a["blocked_by_opening"].tolist() == [bool(b[f"blocked_{i}"]) for i in range(m)]
        assert sum(a["s_by_opening"]) == a["s"]
        assert a["jammed"] == all(a["blocked_by_opening"])
    files = sorted((folder / "discharges").glob("*.parquet"))
    assert all("s_by_opening" in read_table(f, "discharges", SPEC.key).columns for f in files)


def test_the_report_keeps_the_single_openings(study):
    from granjam.report.tables import study_tables

    _, done = study
    tables = study_tables(done)
    singles = done.discharges[~done.discharges["openings"].str.contains("+", regex=False)]
    row = tables["avalanches"].iloc[0]
    assert row["D"] == 2.0 and row["discharges"] == len(singles)
    assert row["s_mean"] == pytest.approx(singles["s"].mean())
    assert tables["p_arch"]["D"].tolist() == [2.0]


def test_a_group_row_is_not_replayed_as_one_opening(study):
    _, done = study
    row = int(np.flatnonzero(done.discharges["openings"].str.contains("+", regex=False))[0])
    with pytest.raises(ValueError, match="at once"):
        granjam.animation.replay(done, row)
    # A single opening's row is replayed exactly, found by its name, not by its width
    # (the group of two openings of width 2 shares it).
    single = int(np.flatnonzero(~done.discharges["openings"].str.contains("+", regex=False))[0])
    assert granjam.animation.replay(done, single).differences == []
