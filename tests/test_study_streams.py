"""A study's discharge streams (issue 21, item 2): by identity, an opening's rows do not
depend on the other openings of the study; studies recorded with the old by-index
streams keep their keys, load, report, and resume bit for bit with their own scheme, or
are refused by name: never extended with discharges of the other scheme."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

import granjam
from granjam import Model, StudySpec
from granjam.study.manifest import MANIFEST

ROOT = Path(__file__).resolve().parents[1]


def tiny(**changes) -> StudySpec:
    fields = dict(
        model=Model(delta=0.05), gammas=(0.6,), apertures=(2.0, 2.5), n=60, width=7.0, equilibration_taps=2,
        production_taps=6, save_every=2, replicas=1, seed=4, segment_taps=8, discharge_batch=2,
    )  # fmt: skip
    return StudySpec(**{**fields, **changes})


def test_a_recorded_spec_without_the_field_is_by_index_and_keeps_its_key():
    record = json.loads((ROOT / "docs" / "data" / "paper_natural" / "study.json").read_text())
    assert "discharge_streams" not in record["spec"]
    spec = StudySpec.from_dict(record["spec"])
    assert spec.discharge_streams == "by_index" and spec.key == record["study_key"]
    # The by-index form is the recorded form; by identity is a field, and another key.
    assert "discharge_streams" not in spec.to_dict() and StudySpec.from_dict(spec.to_dict()) == spec
    new = spec.replace(discharge_streams="by_identity")
    assert new.to_dict()["discharge_streams"] == "by_identity" and new.key != spec.key
    assert StudySpec.from_dict(new.to_dict()) == new and StudySpec().discharge_streams == "by_identity"
    assert new.differences(spec)[0].startswith("discharge_streams: 'by_identity' != 'by_index'")
    with pytest.raises(ValueError, match="discharge streams must be one of"):
        tiny(discharge_streams="by_place")


def test_an_opening_s_rows_do_not_depend_on_the_study_s_other_openings(tmp_path):
    both = granjam.run_study(tmp_path / "both", tiny(), progress=False)
    alone = granjam.run_study(tmp_path / "alone", tiny(apertures=(2.5,)), progress=False)
    pd.testing.assert_frame_equal(alone.packings, both.packings)
    mine = both.discharges[both.discharges["D"] == 2.5].reset_index(drop=True)
    pd.testing.assert_frame_equal(alone.discharges, mine)


@pytest.fixture(scope="module")
def old(tmp_path_factory) -> granjam.Study:
    """A study recorded with the by-index streams (its spec has no discharge_streams
    field, as every study written before December 2026)."""
    folder = tmp_path_factory.mktemp("old")
    study = granjam.run_study(folder, tiny(discharge_streams="by_index"), progress=False)
    assert "discharge_streams" not in json.loads((folder / "study.json").read_text())["spec"]
    return study


def test_an_old_study_loads_reports_and_resumes_bit_for_bit(old, tmp_path):
    again = granjam.load(old.folder)
    assert again.spec.discharge_streams == "by_index" and again.complete
    tables = granjam.reproduce.report(old.folder, figures=False)
    assert len(tables["avalanches"]) == 2
    # Its discharges are those of the old scheme: pair k from stream k.
    packings = old.packings_of(0.6)
    by_index = granjam.discharges(packings, [2.0, 2.5], model=old.model, seed=4, streams="by_index")
    assert by_index["s"].tolist() == old.discharges["s"].tolist()
    # A batch lost (its record and its file) is rebuilt with the study's own scheme.
    copy = tmp_path / "copy"
    copy.mkdir()
    for path in old.folder.rglob("*"):
        if path.is_file():
            (copy / path.relative_to(old.folder)).parent.mkdir(parents=True, exist_ok=True)
            (copy / path.relative_to(old.folder)).write_bytes(path.read_bytes())
    unit = sorted((copy / MANIFEST).glob("*_p2-3.json"))[0]
    for rel in json.loads(unit.read_text())["files"]:
        (copy / rel).unlink()
    unit.unlink()
    assert not granjam.load(copy).complete
    resumed = granjam.run_study(copy, granjam.load(copy).spec, progress=False)
    pd.testing.assert_frame_equal(resumed.discharges, old.discharges)


def test_an_old_study_is_not_extended_with_the_new_streams(old):
    records = sorted(p.name for p in (old.folder / MANIFEST).iterdir())
    with pytest.raises(
        ValueError, match=r"discharge_streams: 'by_identity' != 'by_index'.*discharge_streams='by_index'"
    ):
        granjam.run_study(old.folder, tiny(), progress=False)
    assert sorted(p.name for p in (old.folder / MANIFEST).iterdir()) == records
    # The two schemes give other discharges: a mix would be two studies in one.
    new = granjam.discharges(old.packings_of(0.6), [2.0, 2.5], model=old.model, seed=4)
    assert new["s"].tolist() != old.discharges["s"].tolist()
