"""One avalanche of a flow sequence replayed exactly (issue 32, item 4): of a Flow and of a
study's sequence (granjam.animation.replay_avalanche), and by `granjam animate --flow`."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import FlowSpec, Model, StudySpec, cli
from granjam.animation import replay_avalanche

MODEL = Model(delta=0.05)


@pytest.fixture(scope="module")
def silo():
    return granjam.deposit(granjam.random_initial(120, 8, seed=1), 8, MODEL, seed=1)


@pytest.mark.parametrize(
    "rules", [dict(unjam="remove"), dict(unjam="remove", remove="arch"), dict(unjam="blast"), dict(unjam="tap")]
)
def test_each_avalanche_of_a_recirculating_flow_is_replayed_as_recorded(silo, rules):
    f = granjam.flow(silo, 2.5, avalanches=4, model=MODEL, seed=3, refill="recirculate", **rules)
    for i in range(4):
        r = replay_avalanche(f, i, start=silo, every=50)
        assert r.differences == [], (i, r.differences)
        row, exits = f.avalanches.iloc[i], f.exits[f.exits["avalanche"] == i]
        assert r.discharge.avalanche_size == row["s"] == len(r.recorded_exits)
        assert np.array_equal(r.labels[r.discharge.exited], exits["disk"].to_numpy())
        assert np.array_equal(r.labels[r.discharge.kept][r.discharge.blocking_arch], row["members"])
        assert len(r.removed) == row["removed"]
        # After a removal too: the core takes the disks out first, as the sequence did.
        assert r.frames.discharge.avalanche_size == row["s"] and len(r.frames) > 1
    # The last avalanche leaves the flow's final silo, refilled, with its labels.
    assert np.array_equal(r.after.positions, f.packing.positions) and np.array_equal(r.after_labels, f.labels)
    assert len(r.after) == len(silo)


def test_a_replay_reports_what_the_records_do_not_say(silo):
    f = granjam.flow(silo, 2.5, unjam="tap", avalanches=3, model=MODEL, seed=3)
    f.avalanches.loc[1, "s"] += 1
    exits = f.exits.copy()
    at = np.flatnonzero(exits["avalanche"] == 2)
    exits.loc[at[:2], "disk"] = exits.loc[at[:2][::-1], "disk"].to_numpy()
    forged = type(f)(f.avalanches, exits, f.packing, f.labels, f.model, f.scene, f.settings, f.stopped, f.transient)
    assert any(d.startswith("s:") for d in replay_avalanche(forged, 1, start=silo).differences)
    assert any(d.startswith("exits: disks") for d in replay_avalanche(forged, 2, start=silo).differences)
    # Another start is another flow: its avalanche 0 is not the recorded one.
    other = granjam.tap(silo, 1.0, model=MODEL, seed=9)
    assert replay_avalanche(f, 0, start=other).differences


def test_bad_avalanches_and_sources_are_refused_by_name(silo):
    f = granjam.flow(silo, 2.5, unjam="tap", avalanches=2, model=MODEL, seed=3)
    with pytest.raises(ValueError, match="avalanche 2: the flow has 2 avalanches"):
        replay_avalanche(f, 2, start=silo)
    with pytest.raises(ValueError, match="avalanche must be >= 0"):
        replay_avalanche(f, -1, start=silo)
    with pytest.raises(TypeError, match="avalanche must be an int"):
        replay_avalanche(f, 1.0, start=silo)
    with pytest.raises(TypeError, match="start must be the Packing"):
        replay_avalanche(f, 0)
    with pytest.raises(ValueError, match="gamma, packing and item name a study's sequence"):
        replay_avalanche(f, 0, start=silo, gamma=1.0)
    with pytest.raises(TypeError, match="a granjam.Flow or a Study"):
        replay_avalanche("flow", 0)


SPEC = StudySpec(
    model=MODEL, gammas=(1.0,), apertures=(2.5,), n=100, width=8.0, equilibration_taps=2, production_taps=4,
    save_every=2, replicas=1, seed=3, segment_taps=4, flows=FlowSpec(avalanches=5, segment=2, unjam="blast"),
)  # fmt: skip


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return granjam.run_study(tmp_path_factory.mktemp("replay") / "s", SPEC, progress=False, threads=1)


def test_an_avalanche_of_a_study_s_sequence_is_its_row_and_the_sequence_s(study):
    sequence = study.sequence(1.0, 1, 0)
    for i in (0, 3, 4):  # 3 and 4 from the checkpoint of the segment before
        r = replay_avalanche(study, i, packing=1)
        assert r.differences == [], r.differences
        assert r.recorded_exits is None and r.recorded["avalanche"] == i
        assert np.array_equal(r.labels[r.discharge.exited], sequence.exits.query("avalanche == @i")["disk"])
    assert np.array_equal(r.after.positions, sequence.packing.positions)
    with pytest.raises(ValueError, match="avalanche 5: the study's sequences have 5 avalanches"):
        replay_avalanche(study, 5)
    with pytest.raises(ValueError, match="no flow sequence from packing 7"):
        replay_avalanche(study, 0, packing=7)
    with pytest.raises(ValueError, match="gamma must be one of"):
        replay_avalanche(study, 0, gamma=0.5)


def test_granjam_animate_writes_an_avalanche_of_a_study_s_flow(study, tmp_path, capsys):
    out = tmp_path / "a.gif"
    args = ["animate", "--study", str(study.folder), "--flow", "1.0", "0", "0", "--every", "200", "--out", str(out)]
    assert cli.main([*args, "--avalanche", "1"]) == 0
    assert out.stat().st_size > 0 and "as recorded" in capsys.readouterr().out
    assert cli.main([*args, "--avalanche", "9"]) == 2
    assert "avalanche 9: the study's sequences have 5 avalanches" in capsys.readouterr().err
    assert cli.main([*args[:-2], "--out", str(tmp_path / "b.gif")]) == 2
    assert "--avalanche I, both" in capsys.readouterr().err
    assert cli.main([*args, "--avalanche", "1", "--row", "0"]) == 2
    assert "--row name a discharge" in capsys.readouterr().err
    assert cli.main([*args[:4], "1.0", "x", "0", "--avalanche", "1", "--out", str(out)]) == 2
    assert "--flow PACKING must be a whole number" in capsys.readouterr().err
    assert cli.main(["animate", "--flow", "1.0", "0", "0", "--avalanche", "1", "--out", str(out)]) == 2
    assert "give --study" in capsys.readouterr().err


def test_the_silos_of_a_replayed_avalanche_export_to_gsd_and_back(silo, tmp_path):
    f = granjam.flow(silo, 2.5, unjam="blast", avalanches=3, model=MODEL, seed=3)
    r = replay_avalanche(f, 2, start=silo)
    path = tmp_path / "avalanche.gsd"
    granjam.io.write_gsd([r.start, r.discharge.packing, r.after], path)
    back = granjam.io.read_gsd(path)
    for read, written in zip(back, [r.start, r.discharge.packing, r.after]):
        assert np.array_equal(read.positions, written.positions) and np.array_equal(read.supports, written.supports)


def test_granjam_animate_draws_an_avalanche_after_a_removal(tmp_path, capsys):
    spec = SPEC.replace(flows=FlowSpec(avalanches=2, unjam="remove"))
    folder = granjam.run_study(tmp_path / "s", spec, progress=False, threads=1).folder
    args = ["animate", "--study", str(folder), "--flow", "1.0", "0", "0", "--out", str(tmp_path / "a.gif")]
    assert cli.main([*args, "--avalanche", "1", "--every", "200"]) == 0
    captured = capsys.readouterr()
    assert "as recorded" in captured.out and (tmp_path / "a.gif").stat().st_size > 0


def test_a_study_replay_checks_the_silo_after_it_against_the_segment_s_checkpoint(study, tmp_path):
    import shutil

    from granjam.study.storage import flow_checkpoint_path, read_flow_checkpoint, write_flow_checkpoint

    folder = tmp_path / "copy"
    shutil.copytree(study.folder, folder)
    path = flow_checkpoint_path(folder, 1.0, 0, 0, 2, 4)
    state = read_flow_checkpoint(path, SPEC.key)
    state["labels"] = state["labels"][::-1].copy()
    write_flow_checkpoint(path, state, SPEC.key)
    copy = granjam.load(folder)
    assert replay_avalanche(copy, 2).differences == []
    assert replay_avalanche(copy, 3).differences == [
        f"packing: the silo after it is not the study's checkpoint {path.name}"
    ]


def test_an_avalanche_through_two_openings_at_once_is_replayed_and_drawn(tmp_path):
    p = granjam.deposit(granjam.random_initial(160, 12, seed=2), 12, MODEL, seed=2)
    pair = [granjam.Opening(2.5, 3.5), granjam.Opening(2.5, 8.5)]
    f = granjam.flow(p, pair, unjam="blast", avalanches=3, model=MODEL, seed=4)
    for i in range(3):
        r = replay_avalanche(f, i, start=p, every=50)
        assert r.differences == [], (i, r.differences)
        assert (
            r.frames.openings == tuple(pair) and r.frames.discharge.avalanche_by_opening.sum() == f.avalanches["s"][i]
        )
    out = granjam.animation.animate_discharge(r.frames, tmp_path / "two.gif", window=5.0)
    assert out.stat().st_size > 0


def test_a_random_move_order_flow_is_checked_without_snapshots(silo):
    model = MODEL.replace(move_order="random", kernel="plain")
    f = granjam.flow(silo, 2.5, unjam="tap", avalanches=2, model=model, seed=3)
    r = replay_avalanche(f, 1, start=silo)
    assert r.differences == [] and r.frames is None and r.discharge.avalanche_size == f.avalanches["s"][1]


# -- refill="continuous": every disk out back at once, the openings closed at the disks --


@pytest.mark.parametrize("unjam", ["remove", "blast", "tap"])
def test_each_avalanche_of_a_continuous_flow_is_replayed_as_recorded(unjam):
    p = granjam.deposit(granjam.random_initial(80, 8, seed=1), 8, MODEL, seed=1)
    f = granjam.flow(p, 3.0, refill="continuous", unjam=unjam, disks=150, model=MODEL, seed=3)
    last = len(f.avalanches) - 1
    assert f.avalanches["ended"].iloc[last] == "stopped" and f.avalanches["s"].sum() == 150
    for i in range(last + 1):
        r = replay_avalanche(f, i, start=p, every=50)
        assert r.differences == [], (i, r.differences)
        # The snapshots are the core's recirculating discharge: every disk in, at every frame.
        frames = r.frames
        assert frames.recirculating and frames.present(len(frames) - 1).all() and len(frames) > 1
        assert frames.discharge.avalanche_size == f.avalanches["s"][i] and len(frames.discharge.kept) == 80
        assert np.array_equal(frames.positions[-1], r.discharge.packing.positions)
        assert r.stopped == (i == last) and ("stopped" in r.describe()) == (i == last)
    assert np.array_equal(r.after.positions, f.packing.positions) and np.array_equal(r.after_labels, f.labels)


CONTINUOUS_SPEC = StudySpec(
    model=MODEL, gammas=(1.0,), apertures=(3.0,), n=80, width=8.0, equilibration_taps=2, production_taps=4,
    save_every=2, replicas=1, seed=3, segment_taps=4,
    flows=FlowSpec(avalanches=12, segment=3, refill="continuous", disks=120),
)  # fmt: skip


def test_granjam_animate_replays_and_draws_a_continuous_study_s_stopped_avalanche(tmp_path, capsys):
    study = granjam.run_study(tmp_path / "s", CONTINUOUS_SPEC, progress=False, threads=1)
    sequence = study.avalanches.query("packing == 1")
    stop = int(sequence["avalanche"].iloc[-1])
    assert sequence["ended"].iloc[-1] == "stopped" and stop >= 3  # replayed from a segment's checkpoint
    for i in (0, stop):
        r = replay_avalanche(study, i, packing=1, every=100)
        assert r.differences == [] and r.frames.recirculating and r.stopped == (i == stop), r.differences
    with pytest.raises(ValueError, match=f"avalanche {stop + 1} of the sequence from packing 1"):
        replay_avalanche(study, stop + 1, packing=1)
    out = tmp_path / "a.gif"
    args = ["animate", "--study", str(study.folder), "--flow", "1.0", "1", "0", "--every", "200", "--out", str(out)]
    assert cli.main([*args, "--avalanche", str(stop)]) == 0
    printed = capsys.readouterr().out
    assert "stopped (the openings closed" in printed and "as recorded" in printed and out.stat().st_size > 0
