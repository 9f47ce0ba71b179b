"""The classifier of the stepped kernels' moves (``lab/event_share.py``, issue 33, item 4's
premise): it changes nothing of the path, counts every move once, and puts the analytic
cases where they belong (``docs/notebook/delta-limit.md``, "What an event kernel could
skip")."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import granjam
from granjam.reference import deposition as ref_deposition

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lab"))
import event_share  # noqa: E402
from event_share import CLASSES, COUPLED, Classifier, same_packing  # noqa: E402

MODEL = granjam.Model(kernel="plain", delta=0.01)


def classified(start, width, seed=0):
    with Classifier(MODEL.delta) as c:
        packing = ref_deposition.deposit(np.asarray(start, dtype=float), width, model=MODEL, seed=seed)
    return packing, c.counts


def test_a_lone_disk_only_falls_freely():
    _, counts = classified([[2.0, 5.5]], 4.0)
    assert counts["free-fall"] == 500  # a height of 5 at δ = 0.01
    # The base is met by the last step to round-off: at most one zero move finds it.
    assert counts["zero"] <= 1
    assert sum(counts[c] for c in CLASSES if c not in ("free-fall", "zero")) == 0


@pytest.mark.parametrize("seed", range(4))
def test_a_rider_on_a_falling_disk_falls_with_it_after_at_most_a_roll_step(seed):
    # The derived rule (docs/notebook/delta-limit.md): the rider makes one roll step on its
    # falling support, then they fall as one body; the lower disk, the rider beside it, too.
    start = [[2.0, 5.0], [2.3, 5.0 + np.sqrt(1 - 0.09)]]
    _, counts = classified(start, 5.0, seed=seed)
    assert counts["co-fall"] > 2 * 400  # both disks, most of the way down
    # The one roll step, and the support's next fall beside the rider that just rolled.
    assert sum(counts[c] for c in COUPLED) <= 2


@pytest.mark.parametrize("seed", [0, 1])
def test_the_instruments_change_nothing_and_count_every_move_once(seed):
    start = granjam.random_initial(60, 6.0, seed=seed)
    packing, counts = classified(start, 6.0, seed=seed)
    assert same_packing(packing, granjam.deposit(start, 6.0, model=MODEL, seed=seed))
    _, stats = ref_deposition.deposit(start, 6.0, model=MODEL, seed=seed, stats=True)
    assert sum(counts.values()) == stats["moves"]
    assert counts["zero"] == stats["zero_moves"]
    # A pour of 60 disks does have motion coupled to moving contacts.
    assert sum(counts[c] for c in COUPLED) > 0


def test_the_patch_is_undone_on_exit():
    saved = (ref_deposition._Deposition.move_disk, ref_deposition._Deposition.others)
    with Classifier(MODEL.delta):
        assert ref_deposition._Deposition.move_disk is not saved[0]
    assert (ref_deposition._Deposition.move_disk, ref_deposition._Deposition.others) == saved


def test_the_report_refuses_a_case_whose_path_differed(tmp_path):
    record = dict.fromkeys(CLASSES, 1)
    record.update(
        moves=len(CLASSES), same=False, case="tap", gamma=1.0, delta=0.0062, packing=0, disks_out=0, cpu_s=1.0
    )
    (tmp_path / "tap.json").write_text(json.dumps(record))
    with pytest.raises(SystemExit, match="differs"):
        event_share.cmd_report(SimpleNamespace(out=str(tmp_path), data=str(tmp_path / "data")))


def test_disks_of_other_sizes_are_refused_by_name():
    start = granjam.random_initial(20, 6.0, seed=1, sizes=granjam.Bidisperse(1.4))
    with Classifier(MODEL.delta), pytest.raises(ValueError, match="equal disks"):
        ref_deposition.deposit(start, model=MODEL, seed=0)


def test_a_case_made_from_another_study_is_refused_not_reused(tmp_path):
    (tmp_path / "tap.json").write_text(json.dumps({"study": "chains/a", "case": "tap"}))
    event_share.run_case(tmp_path, "tap", lambda: pytest.fail("a done case is not run again"), "chains/a")
    with pytest.raises(SystemExit, match="made from the study"):
        event_share.run_case(tmp_path, "tap", lambda: pytest.fail("not run"), "chains/b")
